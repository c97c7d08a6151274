// Scenes in display space: the default procedural scene, placing a cloud in the display
// volume, and the rules that give every point a colour and a splat radius.
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include "core/point_cloud.h"
#include "core/status.h"
#include "display/display.h"

namespace px {

// The default scene, used when no input is given: 1,008,000 coloured points, deterministic,
// about 1.0 x 0.56 x 0.6 scene units (fit it to a display): a checkered backdrop behind the
// ZPP, a striped sphere in front of it, a torus through it and five cubes receding in
// depth. Radii are set from the known sampling spacing. time (seconds) animates it: the
// sphere moves in depth, the torus turns, the cubes slide across; time 0 is the still scene.
PointCloud default_scene(double time = 0.0);

// The same scene with `points` points (exactly, from 1,000 up): every part's samples per
// axis are scaled by sqrt(points / 1,008,000), rounded (the sphere's count takes up the
// rounding), and its radii follow from its spacing as above, so the surfaces stay closed.
// kDefaultScenePoints gives exactly the scene above, bit for bit.
inline constexpr std::size_t kDefaultScenePoints = 1008000;
PointCloud default_scene(double time, std::size_t points);

// The default scene frame after frame: its shapes, colours and radii are made once, here
// (the sphere's and the torus's trigonometry); a frame only moves the parts (the sphere in
// depth, the torus about its axis, the cubes across), bit for bit what
// default_scene(time, points) gives.
class DefaultScene {
 public:
  explicit DefaultScene(std::size_t points = kDefaultScenePoints);
  std::size_t size() const { return rest_.size(); }
  PointCloud at(double time) const;
  // The same into out, whose buffers (those of an earlier frame) are reused.
  void at(double time, PointCloud& out) const;

  // What at() moves, for a device that moves the parts where their points are
  // (gl/gpu_motion.h): each part's first point (the backdrop before the sphere never moves),
  // the tables its motion reads, and the torus's fixed placement. A sphere point k moves to
  // z = sphere_z(time) + sphere_dz[k]; torus point (i, j) (i around the ring, j around the
  // tube, nv = torus_ring.size()) to x = cx + ring[j] cos_i, y = cy + (ring[j] sin_i cos_tilt
  // - height[j] sin_tilt), z = ring[j] sin_i sin_tilt + height[j] cos_tilt, with (cos_i, sin_i)
  // = torus_turn(i, time); cube c's point k to x = cube_x(c, time) + cube_dx[k]; every sum in
  // double, rounded to float once.
  struct Parts {
    std::size_t sphere_begin = 0, torus_begin = 0, cubes_begin = 0;
    int torus_u = 0;
    const std::vector<double>* sphere_dz = nullptr;
    const std::vector<double>* torus_ring = nullptr;
    const std::vector<double>* torus_height = nullptr;
    const std::vector<double>* cube_dx = nullptr;  // one cube's (every cube alike)
    double torus_cx = 0, torus_cy = 0, cos_tilt = 1, sin_tilt = 0;
  };
  static constexpr int kCubes = 5;
  Parts parts() const;
  static double sphere_z(double time);
  std::array<double, 2> torus_turn(int i, double time) const;  // cos, sin of ring sample i's angle
  static double cube_x(int c, double time);

 private:
  PointCloud rest_;  // the scene at time 0
  std::size_t sphere_begin_ = 0, torus_begin_ = 0, cubes_begin_ = 0;  // where each part's points start
  std::vector<double> sphere_dz_;  // each sphere point's depth about the sphere's centre
  int torus_u_ = 0;                // samples around the ring; the tube's are the tables below
  std::vector<double> torus_ring_, torus_z_;  // per sample around the tube: its distance from the axis, its height
  std::vector<double> cube_dx_;    // one cube's samples: x about its centre (every cube alike)
};

enum class FitMode { Auto, None };

// How a cloud was placed: display = (file - centre) * scale, metres.
struct Placement {
  std::array<double, 3> centre{0, 0, 0};  // file coordinates (origin included)
  double scale = 1.0;
};

// Auto: centre the cloud's bounding box on the ZPP and scale it uniformly (depth too) so it
// fills 80% of the ZPP width or height, whichever binds (a cloud with depth only fills 80% of
// the smaller side with its depth; a point keeps scale 1). None: file coordinates are metres
// in display space, unchanged. Either way the cloud's origin becomes (0, 0, 0) and radii
// scale with it.
Placement fit_to_display(PointCloud& cloud, const Display& d, FitMode mode);

// The placement fit_to_display would use, without applying it; and applying one (so that
// every frame of a sequence keeps the first frame's placement and its motion shows).
Placement compute_placement(const PointCloud& cloud, const Display& d, FitMode mode);
// The same from a cloud's bounds in file coordinates (origin included; min <= max), for one
// that is never all in memory (source/large_scan.h).
Placement compute_placement(const std::array<double, 3>& min, const std::array<double, 3>& max, const Display& d, FitMode mode);
void apply_placement(PointCloud& cloud, const Placement& p);

// A placed cloud turned by `deg` about the display's vertical axis (bench's --turn: FramePlacer),
// into out, in float: x' = c x + s z, z' = -s x + c z with c, s the float cosine and sine. What
// the turn leaves alone (y, colour, radius) is copied when out is not in's size.
void turn_about_vertical(const PointCloud& in, double deg, PointCloud& out);

// A frame to be moved where its points are kept (a backend's device:
// FrameBackend::build_moved_lod_on_device) rather than on the host: a frame of the default scene
// (the scene, the frame's time and the stream's placement), or a still placed cloud turned
// (scene null: turned, by turn_deg).
struct SceneMotion {
  const DefaultScene* scene = nullptr;
  double time = 0;
  Placement placement;
  const PointCloud* turned = nullptr;
  double turn_deg = 0;
  // The frame on the host: the parts moved at time, then placed (FramePlacer's frame of it),
  // or the still cloud turned as FramePlacer turns it.
  void at(PointCloud& out) const {
    if (!scene) {
      turn_about_vertical(*turned, turn_deg, out);
      return;
    }
    scene->at(time, out);
    apply_placement(out, placement);
  }
};

// Splat radius from neighbour spacing: radius = kRadiusPerSpacing * mean 8-NN distance.
// A regular grid of spacing h needs 0.59 (0.707 h / 1.207 h); scans are irregular: on the
// Stanford dragon 0.75 leaves 10-13 pin-holes per 480 x 270 view, 0.85 one to three, 1.0
// none (tests/render/dragon_test.cpp). Silhouettes grow by about r - h / 2 = 0.7 h, a
// fraction of a pixel at the display's view sizes.
inline constexpr float kRadiusPerSpacing = 1.0f;
inline constexpr int kSpacingNeighbors = 8;

// Fills what the cloud lacks: radius from k-NN spacing; colour, when the file had none,
// from the surface's shape (colour ramp by height times Lambert shading from estimated
// normals, light from the upper left front). Computed once per cloud, before placement,
// so every method renders the same colours. Needs at least 2 points for the k-NN; a single
// point gets radius 0 (one subpixel). The frame sources use the colour policy instead
// (scene/color.h: complete_attributes(cloud, mode), apply_color_policy), which also ignores a
// constant colour and can colour by intensity or normal.
void complete_attributes(PointCloud& cloud);

// The shape-shading rule alone: height ramp (bounding-box y, bottom to top) times
// 0.2 + 0.8 max(0, n . l). normals: one unit vector per point.
void shade_by_shape(PointCloud& cloud, const std::vector<std::array<float, 3>>& normals);

}  // namespace px
