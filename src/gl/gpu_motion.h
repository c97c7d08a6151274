// The animated default scene moved on the GPU (docs/gpu.md "The default scene's motion on the
// GPU"): its parts uploaded once (the placed points, whose still coordinates, radii and colours
// no frame changes, and the tables DefaultScene::at moves them by), then each frame only its
// transforms (the sphere's depth, the cubes' x, the torus's turn: a cosine and sine per sample
// around its ring) and a compute shader (shaders/scene_motion.comp) that moves and places the
// moving parts' points into the input of the GPU's level of detail (gpu_lod.h), which then
// builds from them: no point crosses from the host a frame. The points are DefaultScene::at's
// then apply_placement's bit for bit where the driver's doubles are IEEE's (llvmpipe). Needs
// a current GlContext (gl/context.h) and its thread. A still cloud turned (bench's --turn) is
// moved the same way: uploaded once, each frame only its angle.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "core/point_cloud.h"
#include "core/status.h"
#include "gl/gpu_lod.h"
#include "gl/program.h"
#include "gl/resources.h"
#include "scene/scene.h"

namespace px {

class GpuSceneMotion {
 public:
  // Compiles the shader (an error names the shader and line).
  static StatusOr<std::unique_ptr<GpuSceneMotion>> make();
  GpuSceneMotion(const GpuSceneMotion&) = delete;
  GpuSceneMotion& operator=(const GpuSceneMotion&) = delete;

  // motion's frame moved into lod's input (GpuLodBuilder::input): placed, a frame of the
  // scene (FramePlacer's, placed by motion.placement, colours and radii as the source gave
  // them), whose still coordinates, radii and colours every frame keeps. The parts are
  // uploaded when the scene, placed or the placement is new to this (and copied into lod's
  // input when another filled it since), otherwise only the frame's transforms. An error when placed is not the scene's size.
  // A still cloud's turn (motion.scene null: placed is motion.turned) likewise: its points
  // uploaded once, then each frame only the turn's float cosine and sine (uniforms) and one
  // dispatch of scene_motion.comp's TURN, turn_about_vertical's arithmetic in float, `precise`.
  Status move(const SceneMotion& motion, const PointCloud& placed, GpuLodBuilder& lod);
  // Bytes written to the GPU since this was made: the parts (once) and every frame's
  // transforms; and the last frame's transforms alone.
  std::uint64_t uploaded_bytes() const { return uploaded_bytes_; }
  std::size_t frame_bytes() const { return frame_bytes_; }

 private:
  GpuSceneMotion() = default;
  Status turn(const SceneMotion& motion, const PointCloud& placed, GpuLodBuilder& lod);
  // The parts (or a turned cloud's points) into rest_ and the tables, once; counted.
  void put_once(GlBuffer& b, const void* data, std::size_t bytes);

  GlProgram move_, turn_program_;
  GlBuffer sphere_dz_, ring_, height_, cube_dx_, turn_;
  std::array<GlBuffer, 5> rest_;  // the placed points: x, y, z, radius, colour
  const DefaultScene* scene_ = nullptr;
  const PointCloud* placed_ = nullptr;  // (with its size and placement: what rest_ holds)
  std::size_t points_ = 0;
  Placement placement_;
  std::uint64_t tag_ = 0;  // lod's input tag while it holds rest_
  std::vector<std::array<double, 2>> turn_table_;
  std::uint64_t uploaded_bytes_ = 0;
  std::size_t frame_bytes_ = 0;
};

}  // namespace px
