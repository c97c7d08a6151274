// Frames rendered continuously on a thread of their own, for a window: the newest finished
// frame is always there to show, whatever the window is doing, and what the user changes
// (the cloud's pose, the splat size, the method, the level of detail) applies from the next
// frame on.
#pragma once

#include <array>
#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/image.h"
#include "core/status.h"
#include "display/display.h"
#include "render/frame_backend.h"
#include "render/frame_renderer.h"
#include "source/frame_source.h"

namespace px {

// How the user has moved the cloud in front of the panel (display space, metres): turned
// by yaw about the vertical axis and pitch about the horizontal one, through the cloud's
// centre, then moved by offset; splats scaled by splat_scale.
struct ViewPose {
  double yaw_deg = 0, pitch_deg = 0;
  std::array<double, 3> offset{0, 0, 0};
  double splat_scale = 1.0;
  bool identity() const {
    return yaw_deg == 0 && pitch_deg == 0 && offset == std::array<double, 3>{0, 0, 0} && splat_scale == 1.0;
  }
  friend bool operator==(const ViewPose&, const ViewPose&) = default;
};

// The pose as the camera's motion (splat.h PointPose) for a cloud whose bounding box has this
// centre: turned about it, then moved by the offset; splats scaled.
PointPose point_pose(const ViewPose& pose, const std::array<double, 3>& centre);

// A finished frame, as the window takes it.
struct LiveFrame {
  std::size_t serial = 0;     // frames finished so far (1 for the first)
  Image<Rgba8> eia;           // empty when device_eia is set
  // The EIA where the backend left it, for a window sharing its objects (Window::show_buffer):
  // when the window needs no pixels on the host (set_host_eia) and the backend shares it
  // (FrameBackend::shared_eia); the backend renders no later frame into it while this lives.
  std::shared_ptr<const DeviceEia> device_eia;
  std::vector<Image<Rgba8>> references;  // the warping methods' (colour), Corner order
  FrameReport report;
  double frame_ms = 0;        // source, pose and render
  Method method = Method::Mvr;
  std::optional<CopcReadStats> copc;  // a COPC file's nodes and points rendered, against the file's
};

class LiveRenderer {
 public:
  // max_frames: stop after this many (0: until stop()). backend: where the frames render
  // (empty: the CPU), called on the renderer's own thread (a GL backend's context is made
  // current there; an error stops the renderer); the EIA of each frame is read back from it
  // unless host_eia is false and the backend shares it (LiveFrame::device_eia).
  // placer: how the frames are placed (fit, --radii auto's deferral), as for render and bench.
  // host_eia: whether each frame's EIA is read back into LiveFrame::eia where the backend
  // could hand it over on its device instead (set_host_eia changes it).
  // A still cloud's level of detail is built once, as render builds it, whatever the pose:
  // the pose moves the camera (PointPose), not the points. A source whose points follow the
  // pose (FrameSource::posed: a COPC file) is told each new one, turned about the centre of
  // its placement bounds; when it has newer points, made ready on its own thread by this
  // level of detail (PlacerSettings::lod: placed, radii, level of detail), the next frame
  // swaps them in and the frames after render them (points made ready by an older recipe,
  // say a new tolerance's, are loaded, placed and built by the frame).
  LiveRenderer(FrameSource& source, const Display& d, const PlacerSettings& placer, const RenderSettings& settings,
               std::size_t max_frames = 0, BackendFactory backend = {}, bool host_eia = true);
  LiveRenderer(FrameSource& source, const Display& d, FitMode fit, const RenderSettings& settings, std::size_t max_frames = 0,
               BackendFactory backend = {}, bool host_eia = true)
      : LiveRenderer(source, d, PlacerSettings{fit, std::nullopt, std::nullopt, std::nullopt, std::nullopt}, settings, max_frames, std::move(backend),
                     host_eia) {}
  ~LiveRenderer();  // stops the thread
  LiveRenderer(const LiveRenderer&) = delete;
  LiveRenderer& operator=(const LiveRenderer&) = delete;

  void set_pose(const ViewPose& pose);
  // Frames from the next on: the EIA's pixels read back to the host (what the window shows
  // needs them: one view, the simulated viewer), or, where the backend shares it, left on the
  // device (LiveFrame::device_eia; the CPU's are on the host whatever this says).
  void set_host_eia(bool host);
  // A new method or level-of-detail tolerance: a new stream from the next frame.
  void set_settings(const RenderSettings& settings);
  RenderSettings settings() const;
  // Frames from the next on coloured by `mode` (the source reloaded). When its frame cannot
  // be coloured so (no such channel), the previous mode stays and notice() says why.
  void set_color_mode(ColorMode mode);
  ColorMode color_mode() const;
  // What the renderer has to tell since the last call (empty: nothing).
  std::string take_notice();
  // Copies the newest frame into out when it is newer than out.serial; true if it did.
  bool newest(LiveFrame& out) const;
  // The error that stopped the thread (a frame that could not be loaded), or ok.
  Status error() const;
  bool finished() const { return finished_; }
  void stop();

 private:
  void run();

  FrameSource& source_;
  Display display_;
  PlacerSettings placer_;
  std::size_t max_frames_;
  BackendFactory backend_;
  mutable std::mutex mutex_;
  RenderSettings settings_;
  ViewPose pose_;
  std::size_t settings_serial_ = 0;
  ColorMode color_mode_ = ColorMode::Auto;
  std::size_t color_serial_ = 0;
  std::string notice_;
  LiveFrame newest_;
  Status error_ = ok_status();
  std::atomic<bool> stop_{false}, finished_{false}, host_eia_{true};
  std::thread thread_;
};

}  // namespace px
