// Where a stream's points come from, frame after frame: the animated default scene, a still
// file, a file sequence (a directory or a glob, one file a frame), and later a network stream
// (docs/architecture.md). A FrameSource gives each frame in file coordinates; FramePlacer puts
// frames into the display, with one placement for the whole stream.
#pragma once

#include <array>
#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/point_cloud.h"
#include "core/progress.h"
#include "core/stage_timer.h"
#include "core/status.h"
#include "display/display.h"
#include "lod/lod.h"
#include "lod/lod_view.h"
#include "scene/color.h"
#include "scene/scene.h"
#include "source/accumulator.h"
#include "source/copc_levels.h"
#include "source/copc_view.h"
#include "splat/splat.h"

namespace px {

// Whether a still COPC file's level of detail is made from its nodes (PlacerSettings::copc_levels).
enum class CopcLevelsUse { Build, File, Auto };

// How a still source's newer points are made ready for the frame off the frame's thread
// (FrameSource::prepare_ahead): FramePlacer's work for them (coloured by `color`, placed by
// `placement`, radii deferred at defer_radii_px as FramePlacer::defer_radii does) and
// FrameRenderer's (their level of detail built by `lod`, lod_build_options' rule).
struct FrameRecipe {
  Display display;
  Placement placement;
  ColorPolicy color;
  std::optional<double> defer_radii_px;
  LodPolicy lod;
  // A COPC set's level of detail: made from its nodes or built, as FramePlacer decides a still
  // COPC file's (PlacerSettings::copc_levels).
  CopcLevelsUse copc_levels = CopcLevelsUse::Build;
};

// A still source's points made ready by a FrameRecipe: what the frame swaps in.
struct ReadyFrame {
  PointCloud cloud;        // display space, coloured, radii as FramePlacer gives them
  std::optional<Lod> lod;  // built from cloud (none: cloud is empty)
  StageTimer stages;       // where they were made: load, attributes, fit, radii, lod
};

// The points of a ReadyFrame placed and given their radii and level of detail by `recipe`,
// as FramePlacer and FrameRenderer make them from `cloud` (file coordinates, turned, not
// coloured): the same points, radii and level of detail. Timed into the frame's stages.
// nodes: the COPC nodes the points are, in their order (the level of detail then made from
// them where recipe.copc_levels says so, as FramePlacer makes a still file's); null for others.
StatusOr<ReadyFrame> make_ready_frame(PointCloud cloud, const FrameRecipe& recipe, const CopcNodesRead* nodes = nullptr);

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // Frames it holds: the file count of a sequence; 0 when unbounded (the default scene
  // animates for ever, a still file is the same every frame).
  virtual std::size_t frame_count() const = 0;
  // Whether the points change from frame to frame (false: a still file).
  virtual bool animated() const = 0;
  // One line for reports: "default scene", the file, "N files from FIRST".
  virtual std::string describe() const = 0;
  // Frame f (time f / kFramesPerSecond of the default scene; file f mod the count of a
  // sequence; the file itself for a still file) in file coordinates turned so that the up
  // axis is y, with radius and colour completed by the source's colour policy
  // (scene/color.h apply_color_policy), the LiDAR columns freed once the policy has used them
  // (core/point_cloud.h). Timed as "scene" or "load", "attributes".
  virtual StatusOr<PointCloud> load(std::size_t f, StageTimer& timer) = 0;
  // A frame no longer needed, its buffers for the next load to fill: a source that makes its
  // frames (the default scene) then allocates nothing a frame. Others leave it as it is.
  virtual void recycle(PointCloud&& spent) { static_cast<void>(spent); }
  // What the policy did to the last frame loaded: the colour mode (auto resolved) and the up axis.
  const ColorUse& color_use() const { return color_use_; }
  const ColorPolicy& color_policy() const { return policy_; }
  // The colour and up axis of the frames loaded from now on (a viewer's colour key).
  void set_color_policy(const ColorPolicy& policy) { policy_ = policy; }
  // When frame f was seen, in seconds: f / kFramesPerSecond, or a stream's send time.
  virtual double time_s(std::size_t f) const { return double(f) / kFramesPerSecond; }
  // --accumulate: every FramePlacer of this source keeps what its recent frames saw
  // (source/accumulator.h) and hands out the scene built so far; nothing: each frame alone.
  void set_accumulation(const std::optional<AccumulateOptions>& a) { accumulation_ = a; }
  const std::optional<AccumulateOptions>& accumulation() const { return accumulation_; }
  // Told now and then while a file is read: ("reading FILE", points done, points in it).
  void set_progress(StageProgress p) { progress_ = std::move(p); }
  // A still file to be shown on d, placed by fit, at this level-of-detail tolerance, with the
  // camera where the display puts it (no pose, no turn): a COPC file then reads only the
  // nodes that the display shows (source/copc_view.h), with radii from their spacing, and is
  // placed by its header's bounds (placement_bounds). Other sources and formats ignore it.
  virtual void show_on(const Display& d, FitMode fit, double tolerance_px) {
    static_cast<void>(d), static_cast<void>(fit), static_cast<void>(tolerance_px);
  }
  // After a load: what a COPC file's read took of it (nodes, points, pages), if it was one
  // read through show_on.
  virtual std::optional<CopcReadStats> copc_read() const { return std::nullopt; }
  // After such a load: its nodes, in the order of the loaded points (source/copc_levels.h
  // makes the level of detail from them); null for anything else.
  virtual const CopcNodesRead* copc_nodes() const { return nullptr; }
  // After a load: the bounds (the cloud's frame, turned, origin included) to place the frame
  // by, when they are not the loaded points' own (a COPC file read in part: the whole file's).
  virtual std::optional<std::pair<std::array<double, 3>, std::array<double, 3>>> placement_bounds() const { return std::nullopt; }
  // A still source whose points follow the camera (a COPC file in a window: source/
  // copc_loader.h): told each new pose (the camera's motion, splat.h), it reads what the
  // display shows under it on a thread of its own, and says updated() once there are newer
  // points than the last load's (the frame then loads and places them again: FramePlacer
  // anew). Others ignore the pose and are never updated.
  virtual void posed(const PointPose& pose) { static_cast<void>(pose); }
  virtual bool updated() const { return false; }
  // Such a source's newer points made ready on its own thread by `recipe` (make_ready_frame)
  // from now on; take_ready hands the newest made so when it is newer than the last load's
  // (that load then is it: copc_read, updated), else null (the frame loads them itself).
  // Others make nothing.
  virtual void prepare_ahead(const FrameRecipe& recipe) { static_cast<void>(recipe); }
  virtual std::shared_ptr<const ReadyFrame> take_ready() { return nullptr; }
  // The animated default scene that load() moves, made by the first load (else null): for a
  // device that moves its parts itself (FramePlacer::move_on_device).
  virtual const DefaultScene* scene() const { return nullptr; }
  // What the source has to tell since the last call (a load under a pose that failed, the
  // last good points kept); empty: nothing.
  virtual std::string take_notice() { return {}; }

  static constexpr double kFramesPerSecond = 30.0;

 protected:
  explicit FrameSource(const ColorPolicy& policy) : policy_(policy) {}
  StageProgress progress_;
  // Turns and colours a loaded frame by the policy; an error names `what` (the file).
  Status complete(PointCloud& cloud, const std::string& what, StageTimer& timer);

 private:
  ColorPolicy policy_;
  ColorUse color_use_;
  std::optional<AccumulateOptions> accumulation_;
};

// input: "" for the default scene, a file, a directory or a glob pattern (the files of a
// directory are those whose extension io/cloud_io.h reads; frames in name order).
// scene_points: the default scene with this many points (0: its own 1,008,000); an error with
// an input, which has its own points. policy: how every frame is coloured and which way is up
// (scene/color.h; the default: auto colour, the format's up axis).
StatusOr<std::unique_ptr<FrameSource>> open_frame_source(const std::string& input, std::size_t scene_points = 0,
                                                         const ColorPolicy& policy = {});

// The files of an input that is a file, a directory or a glob, as open_frame_source reads
// them: a directory's files whose extension io/cloud_io.h reads, or a glob's matches, in name
// order (sequence: true); else the file itself. An error when a directory or glob has none.
struct FrameFiles {
  std::vector<std::string> files;
  bool sequence = false;
};
StatusOr<FrameFiles> frame_files(const std::string& input);

// How many frames to render from `first`: `requested` (0: every file of a sequence from
// first on, else one); an error when a sequence holds fewer.
StatusOr<std::size_t> frames_to_render(const FrameSource& source, std::size_t first, std::size_t requested);

// The default scene's point counts that --scene-points accepts.
inline constexpr std::size_t kMinScenePoints = 1000, kMaxScenePoints = 50000000;

// One frame in display space, as FramePlacer delivers it.
struct PlacedFrame {
  const PointCloud* cloud = nullptr;  // valid until the next call
  // cloud's level of detail, built off the frame's thread by PlacerSettings::lod (a source's
  // ReadyFrame), to render from (FrameRenderer::render(const Lod&, ...)); null: none built.
  const Lod* lod = nullptr;
  bool changed = true;  // false: the same points as the previous frame
  StageTimer stages;    // how it was made: scene|load, attributes, fit, motion
  // Set (FramePlacer::move_on_device): cloud is an earlier frame of the default scene, placed,
  // and this frame is that scene at motion's time, to be moved where the points are
  // (FrameRenderer::render's motion); nothing was moved on the host.
  std::optional<SceneMotion> motion;
};

// How a FramePlacer places a stream's frames: the fit, a still file's turn a frame, and (set)
// radii deferred at that level-of-detail tolerance (FramePlacer::defer_radii).
struct PlacerSettings {
  FitMode fit = FitMode::Auto;
  std::optional<double> turn_deg;
  std::optional<double> defer_radii_px;
  // A still source shown at this tolerance with no turn: FrameSource::show_on.
  std::optional<double> show_tolerance_px;
  // The renderer's level of detail (set, enabled): a still source with no turn whose points
  // follow the pose makes its newer points ready off the frame's thread by it
  // (FrameSource::prepare_ahead), so the frame that takes them swaps them in (PlacedFrame::lod).
  std::optional<LodPolicy> lod;
  // A still COPC file read through show_on: its level of detail made from the nodes read
  // (source/copc_levels.h lod_from_copc, timed as "lod") once placed and given radii, handed
  // with the frame (PlacedFrame::lod; take_file_lod) instead of built by the renderer: always
  // (File), or only where the points come with radii of their own (Auto: k-NN, where views
  // splat the points read; where the level of detail makes the radii of a dense sample, the
  // build's averaged cells scored better: docs/io-lod.md), or never (Build).
  CopcLevelsUse copc_levels = CopcLevelsUse::Build;
};

// A source's frames put into the display: the placement (--fit) is decided once per stream,
// from the source's frame 0 whatever frame comes first, so frame f always lands in the same
// place and the motion between frames shows. A still file is loaded and placed once; with a
// turn it is turned by f x turn_deg about the display's vertical axis at frame f (bench's
// motion, so that every frame does the whole work). A moving source with an accumulation
// adds each placed frame to a voxel grid in display space (cells of the display's finest
// useful cell, or of the first frame's median splat radius where that is coarser, unless the
// accumulation sets one) and hands out the grid's voxels instead, timed as "accumulate".
class FramePlacer {
 public:
  FramePlacer(FrameSource& source, const Display& d, FitMode fit, std::optional<double> turn_deg = std::nullopt);
  FramePlacer(FrameSource& source, const Display& d, const PlacerSettings& settings);

  StatusOr<PlacedFrame*> frame(std::size_t f);

  // The camera's pose the next frames are seen under, for a source whose points follow it
  // (FrameSource::posed); once it has newer points, the next frame loads and places them
  // (changed), as the first did.
  void posed(const PointPose& pose) { source_.posed(pose); }
  // Whether frames change (an animated source, or a turning one): the level of detail's policy.
  bool animated() const { return source_.animated() || turn_deg_.has_value(); }
  const FrameSource& source() const { return source_; }
  // Valid once a frame was asked for.
  const Placement& placement() const { return placement_; }
  std::array<double, 3> file_origin() const { return file_origin_; }  // the placing frame's origin
  std::size_t dropped() const { return dropped_; }                    // the last frame's
  // The accumulation's state after the last frame, when there is one.
  std::optional<AccumulatorStats> accumulation_stats() const;
  // Radii only where a view splats the input (--radii auto): the source leaves missing radii
  // missing, and each placed frame gets exact k-NN radii (scene.h) only when it is sampled
  // too sparsely for a level of detail at this tolerance to stand for it (lod_view.h
  // needs_point_radii), timed as "radii"; otherwise the level of detail makes them from its
  // cells. The renderer's LodPolicy must be enabled. Call before the first frame.
  void defer_radii(double lod_tolerance_px);
  // The renderer's level of detail from the next frame on (PlacerSettings::lod; none: the
  // source makes nothing ready): points made ready by the last one are loaded again, and a
  // still source already placed is handed the new recipe at once (FrameSource::prepare_ahead:
  // a COPC loader then reads the nodes the new tolerance chooses).
  void set_lod(const std::optional<LodPolicy>& lod);
  // A still source whose frame is no longer needed as points (its level of detail is built
  // and holds no level 0): the placed cloud is freed; no frame may be asked for after this.
  void release_still() { still_ = PointCloud{}; }
  // Frames of the animated default scene handed out unmoved from the second on
  // (PlacedFrame::motion: the renderer's backend moves them, FrameRenderer::
  // moves_scene_on_device), where the source is that scene, nothing is accumulated and its
  // colours are the scene's own with y up (rgb, as auto makes them); and a still cloud with a
  // turn (and radii) handed out unturned from the first frame on, its motion the angle
  // (SceneMotion::turned); else as before.
  void move_on_device(bool on) { move_on_device_ = on; }
  // Whether the last frame was handed out without radii.
  bool radii_deferred() const { return frame_.cloud && frame_.cloud->radius.empty() && frame_.cloud->size() > 0; }
  // The level of detail made from a COPC file's nodes (PlacerSettings::copc_levels) for the
  // last frame, moved out (the frames after it get none); nullopt when none was made.
  std::optional<Lod> take_file_lod();

 private:
  FrameSource& source_;
  Display display_;
  FitMode fit_;
  std::optional<double> turn_deg_;
  bool placed_ = false;
  Placement placement_;
  std::array<double, 3> file_origin_{0, 0, 0};
  std::size_t dropped_ = 0;
  std::optional<double> defer_tolerance_;             // defer_radii's
  CopcLevelsUse copc_levels_ = CopcLevelsUse::Build;  // PlacerSettings::copc_levels
  std::optional<Lod> file_lod_;                       // its level of detail, when made
  std::optional<LodPolicy> lod_;                      // PlacerSettings::lod
  bool move_on_device_ = false;
  PointCloud unmoved_;                       // move_on_device's: the first frame placed, which later frames stand on
  std::shared_ptr<const ReadyFrame> ready_;  // the still frame, when the source made it ready
  PointCloud still_;                         // a still source, placed
  PointCloud cloud_;                         // the frame handed out (a moving source's, or the turned still one)
  std::unique_ptr<VoxelAccumulator> accumulator_;
  PointCloud accumulated_;  // its voxels, handed out instead of cloud_
  PlacedFrame frame_;
};

}  // namespace px
