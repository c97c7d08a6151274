// The GL backend of the frame renderer (--backend gl; docs/gpu.md): every method's stages as
// OpenGL 4.5 compute shaders (shaders/*.comp): MVR's splat, box-filter resolve and interleave,
// and the warping methods' references, two warp passes (the area warp's at fast quality),
// hole filling and resolve, by the plan the frontend made (render/warp_plan.h). The frame
// renderer still builds the level of detail (moving points' on the GPU with
// PARALLAX_GL_GPU_LOD=1: gl/gpu_lod.h) and makes each view's selection (those levels' chosen
// on the GPU, from tables that stay there, with PARALLAX_GL_GPU_SELECT=1 too: shaders/
// lod_select.comp, the splat's counts in a buffer, its dispatch indirect); the backend keeps
// a level of detail on the GPU (uploaded once, its levels prepared there under each frame's
// pose), uploads other points only when they change, renders batches of views and interleaves
// them into an EIA that stays on the GPU until read back, or is handed to a window that shares
// the backend's objects (share_group.h: parallax view draws it from there).
//
// The splat's fast path is chosen at creation from the context: one 64-bit depth|colour
// atomicMin pass where GL_NV_shader_atomic_int64 exists, else a 32-bit depth atomicMin pass
// and a colour pass (llvmpipe). Both give splat_points()'s "nearest wins, then the smaller
// colour" result.
#pragma once

#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "core/image.h"
#include "core/status.h"
#include "display/display.h"
#include "gl/context.h"
#include "gl/share_group.h"
#include "interleave/interleave.h"
#include "render/frame_backend.h"

namespace px {

// Compiles the shaders (an error names the shader and line) for frames of display d at
// supersample S: an error when one view's supersampled target or the EIA would exceed the
// driver's largest storage block (GL_MAX_SHADER_STORAGE_BLOCK_SIZE). Everything runs on the
// thread that created ctx. A frame whose selected points exceed that block (4 bytes a point
// per array: 33.5 million points on llvmpipe's 128 MiB) is not split yet: rendering it throws
// std::length_error (one line through main's handler). method: a warping method also needs its
// four references (with the largest guard band) and every view's depth (kept for the next
// frame's hole filling) within that block. share: a window's (ctx made by share->make_context()):
// each frame's EIA goes into a buffer of the group's, which shared_eia() hands to the window.
StatusOr<std::unique_ptr<FrameBackend>> make_gl_backend(std::shared_ptr<GlContext> ctx, const Display& d, int supersample,
                                                        Method method = Method::Mvr, std::shared_ptr<GlShareGroup> share = nullptr);

// The bytes of point data `backend` (made by make_gl_backend) has written to the GPU since it
// was made: a level of detail's levels once, other points when their version or pose is new
// (FrameJob::points_version), and the points of a level of detail built on the GPU
// (PARALLAX_GL_GPU_LOD=1: 20 bytes a point a build). For the test that a still cloud's frames upload none after the
// first. A frame's points (not a still hierarchy's) go through a persistent mapped upload ring
// (gl/resources.h GlUploadRing): written once by the host, copied on the GPU.
std::uint64_t gl_point_bytes_uploaded(const FrameBackend& backend);
// The bytes the default scene's motion on the GPU (gl/gpu_motion.h) has written since the
// backend was made: its parts once, then each frame's transforms.
std::uint64_t gl_motion_bytes_uploaded(const FrameBackend& backend);

// Every byte this process has written from the host into GL buffers since it started (points,
// tables, transforms; uniforms are not buffers): bench's upload a frame.
std::uint64_t gl_bytes_written();
// The GL buffers this process has read back (each a wait for the GPU: gl/resources.h) since
// it started, on every thread: bench's read-backs a frame.
std::uint64_t gl_buffer_reads();
// The compute dispatches this process has issued (direct and indirect) since it started, on
// every thread: bench's dispatches a frame (what the host submits; llvmpipe runs each before
// the call returns, a wake-up of its shader threads and a wait: docs/gpu.md).
std::uint64_t gl_dispatches();

// What `backend` (made by make_gl_backend) has read back from the GPU since it was made: the
// EIA (FrameRenderer::eia()), views handed to a sink, every view's depth, a warped frame's 20
// bytes of hole counts when they are asked for (FrameReport::holes). Safe to call from
// another thread while it renders.
GlReadBacks gl_read_backs(const FrameBackend& backend);

// The bytes of the warping methods' tables (both passes' jobs, every view's slopes and id, the
// host's plan values) `backend` has written to the GPU since it was made: a frame of an
// unchanged display, settings and views writes none.
std::uint64_t gl_table_bytes_uploaded(const FrameBackend& backend);

// The warp plan's point-dependent values the last warped frame's shaders read, read back (not
// counted in gl_read_backs): on_gpu where they were reduced there from a level of detail's
// chunk boxes (the GPU builder's, or a still cloud's), else the host plan's. For tests.
struct GlPlanValues {
  float q_min = 0, q_max = 0, q_background = 0;
  Margin guard;
  bool on_gpu = false;
};
GlPlanValues gl_warp_plan_values(const FrameBackend& backend);

// The last frame's selection made on the GPU (PARALLAX_GL_GPU_SELECT=1 with
// PARALLAX_GL_GPU_LOD=1: each camera's level and chunks chosen there, docs/gpu.md), read back
// for the tests that compare it with the host's (LodViewPoints::select_ranges): every
// camera's level and points, and the ranges (level-relative, ascending) of the cameras of the
// frame's last batch of views (its first camera and size). Empty where the last frame's
// selection was the host's.
struct GlGpuSelection {
  struct Camera {
    int level = 0;
    std::size_t points = 0;
    std::vector<std::pair<std::size_t, std::size_t>> ranges;  // the last batch's cameras only
    double sx = 0.0, sy = 0.0;                                // its slopes
  };
  std::vector<Camera> cameras;
  Margin margin;  // the cameras' (a warping method's references' guard band)
  std::size_t batch_first = 0, batch_size = 0;
};
GlGpuSelection gl_gpu_selection(const FrameBackend& backend);

// The interleave stage alone: every view of `views` (the whole grid) under its lenses on the
// GPU, the margin `background`, read back (the same shader render_mvr runs; for its test).
StatusOr<Image<Rgba8>> gl_interleave(std::shared_ptr<GlContext> ctx, const Display& d, const ViewSet& views, Rgba8 background);

}  // namespace px
