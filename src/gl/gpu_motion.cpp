// The default scene's motion on the GPU (gpu_motion.h): the parts' upload, then a frame's
// transforms and one dispatch of shaders/scene_motion.comp.
#include "gl/gpu_motion.h"

#include <cmath>
#include <span>
#include <string>

namespace px {
namespace {

std::uint64_t next_tag() {  // a GpuLodBuilder input tag no other filler has
  static std::uint64_t tag = 0;
  return ++tag;
}

}  // namespace

StatusOr<std::unique_ptr<GpuSceneMotion>> GpuSceneMotion::make() {
  std::unique_ptr<GpuSceneMotion> m(new GpuSceneMotion);
  PX_ASSIGN_OR_RETURN(m->move_, compile_builtin("scene_motion.comp"));
  PX_ASSIGN_OR_RETURN(m->turn_program_, compile_builtin("scene_motion.comp", {"TURN"}));
  return m;
}

void GpuSceneMotion::put_once(GlBuffer& b, const void* data, std::size_t bytes) {
  b.reserve(bytes);
  b.write(data, bytes);
  uploaded_bytes_ += bytes;
}

Status GpuSceneMotion::turn(const SceneMotion& motion, const PointCloud& placed, GpuLodBuilder& lod) {
  const std::size_t n = placed.size();
  PX_ASSERT(motion.turned == &placed);
  PX_RETURN_IF_ERROR(lod.supports(placed));
  if (groups(n, 256) > 65535u)
    return Status::error("GPU motion: " + std::to_string(n) + " points to turn, more than one dispatch's 65,535 workgroups of 256");
  std::array<GlBuffer, 5>& in = lod.input(n);
  if (scene_ || &placed != placed_ || n != points_) {  // the still points, once
    put_once(rest_[0], placed.x.data(), n * 4);
    put_once(rest_[1], placed.y.data(), n * 4);
    put_once(rest_[2], placed.z.data(), n * 4);
    put_once(rest_[3], placed.radius.data(), n * 4);
    put_once(rest_[4], placed.color.data(), n * 4);
    scene_ = nullptr;
    placed_ = &placed;
    points_ = n;
    tag_ = 0;
  }
  if (tag_ == 0 || lod.input_tag() != tag_) {  // lod's input holds another's points: y, radius, colour copied there
    for (const std::size_t k : {1u, 3u, 4u}) in[k].copy(rest_[k], 0, 0, n * 4);
    tag_ = next_tag();
    lod.set_input_tag(tag_);
  }
  // turn_about_vertical's float cosine and sine: the frame's only data (uniforms).
  const float c = float(std::cos(motion.turn_deg * M_PI / 180.0)), s = float(std::sin(motion.turn_deg * M_PI / 180.0));
  frame_bytes_ = 2 * sizeof(float);
  uploaded_bytes_ += frame_bytes_;
  bind_in_order({&rest_[0], &rest_[2], &in[0], &in[2]});
  turn_program_.use();
  turn_program_.set("u_count", unsigned(n));
  turn_program_.set("u_c", c);
  turn_program_.set("u_s", s);
  dispatch(groups(n, 256), 1, 1);
  return ok_status();
}

Status GpuSceneMotion::move(const SceneMotion& motion, const PointCloud& placed, GpuLodBuilder& lod) {
  if (!motion.scene) return turn(motion, placed, lod);
  const DefaultScene& scene = *motion.scene;
  const std::size_t n = scene.size();
  if (placed.size() != n || placed.radius.size() != n || placed.color.size() != n)
    return Status::error("GPU motion: the placed frame has " + std::to_string(placed.size()) + " points (with " +
                         std::to_string(placed.radius.size()) + " radii, " + std::to_string(placed.color.size()) +
                         " colours), the default scene " + std::to_string(n));
  PX_RETURN_IF_ERROR(lod.supports(placed));
  const DefaultScene::Parts parts = scene.parts();
  if (groups(n - parts.sphere_begin, 256) > 65535u)
    return Status::error("GPU motion: " + std::to_string(n - parts.sphere_begin) +
                         " moving points, more than one dispatch's 65,535 workgroups of 256");
  std::array<GlBuffer, 5>& in = lod.input(n);
  const Placement& p = motion.placement;
  if (&scene != scene_ || &placed != placed_ || n != points_ || p.centre != placement_.centre || p.scale != placement_.scale) {
    // The parts, once.
    const auto put = [&](GlBuffer& b, const auto& v) {
      b.reserve(v.size() * sizeof(v[0]));
      b.upload(v);
      uploaded_bytes_ += v.size() * sizeof(v[0]);
    };
    put(sphere_dz_, *parts.sphere_dz);
    put(ring_, *parts.torus_ring);
    put(height_, *parts.torus_height);
    put(cube_dx_, *parts.cube_dx);
    put(rest_[0], placed.x);
    put(rest_[1], placed.y);
    put(rest_[2], placed.z);
    put(rest_[3], placed.radius);
    put(rest_[4], placed.color);
    scene_ = &scene;
    placed_ = &placed;
    points_ = n;
    placement_ = p;
    tag_ = 0;
  }
  if (tag_ == 0 || lod.input_tag() != tag_) {  // lod's input holds another's points: the still ones copied there
    for (std::size_t k = 0; k < 5; ++k) in[k].copy(rest_[k], 0, 0, n * 4);
    tag_ = next_tag();
    lod.set_input_tag(tag_);
  }

  // The frame's transforms: the only upload a frame.
  const double t = motion.time;
  turn_table_.resize(std::size_t(parts.torus_u));
  for (int i = 0; i < parts.torus_u; ++i) turn_table_[std::size_t(i)] = scene.torus_turn(i, t);
  turn_.reserve(turn_table_.size() * 16);
  turn_.upload(turn_table_);
  double cube_x[DefaultScene::kCubes], shift[3];
  for (int c = 0; c < DefaultScene::kCubes; ++c) cube_x[c] = DefaultScene::cube_x(c, t);
  // (apply_placement's origin - centre: the scene's points have origin 0)
  for (int k = 0; k < 3; ++k) shift[k] = -motion.placement.centre[std::size_t(k)];
  frame_bytes_ = turn_table_.size() * 16 + sizeof cube_x + sizeof shift + 2 * sizeof(double);  // (and the sphere's depth, the scale)
  uploaded_bytes_ += frame_bytes_;

  bind_in_order({&sphere_dz_, &ring_, &height_, &cube_dx_, &turn_, &in[0], &in[1], &in[2]});
  move_.use();
  move_.set("u_sphere", unsigned(parts.sphere_begin));
  move_.set("u_torus", unsigned(parts.torus_begin));
  move_.set("u_cubes", unsigned(parts.cubes_begin));
  move_.set("u_count", unsigned(n));
  move_.set("u_nv", unsigned(parts.torus_ring->size()));
  move_.set("u_cube_points", unsigned(parts.cube_dx->size()));
  move_.set("u_sphere_z", DefaultScene::sphere_z(t));
  move_.set("u_cube_x", std::span<const double>(cube_x));
  move_.set("u_torus_cx", parts.torus_cx);
  move_.set("u_torus_cy", parts.torus_cy);
  move_.set("u_cos_tilt", parts.cos_tilt);
  move_.set("u_sin_tilt", parts.sin_tilt);
  move_.set("u_shift", std::span<const double>(shift));
  move_.set("u_scale", motion.placement.scale);
  dispatch(groups(n - parts.sphere_begin, 256), 1, 1);
  return ok_status();
}

}  // namespace px
