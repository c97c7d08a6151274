#include <algorithm>
#include <cmath>
#include <vector>

#include "scene/scene.h"

namespace px {
namespace {

struct Builder {
  PointCloud cloud;
  void add(double x, double y, double z, Rgba8 c, double r) {
    cloud.push(float(x), float(y), float(z));
    cloud.color.push_back(c);
    cloud.radius.push_back(float(r));
  }
};

// Radius that closes the gaps of a sampling with spacing h (grid: >= h / sqrt 2).
constexpr double kCover = 0.8;

// How finely each part is sampled for `points` in all: every count per axis scaled by
// sqrt(points / 1,008,000), rounded, at least 1; the sphere (any count is a Fibonacci
// sphere) takes up what the rounding left, so the total is `points` exactly. At
// 1,008,000 the scale is exactly 1: the default counts.
struct Sampling {
  int backdrop_x = 800, backdrop_y = 450;  // grid
  int sphere = 300000;                     // Fibonacci points
  int torus_u = 600, torus_v = 400;        // around the ring, around the tube
  int cube = 60, cube_border = 3;          // per cube face side; the dark edge band

  explicit Sampling(std::size_t points) {
    const double scale = std::sqrt(double(points) / double(kDefaultScenePoints));
    const auto axis = [&](int n) { return std::max(1, int(std::lround(n * scale))); };
    backdrop_x = axis(backdrop_x);
    backdrop_y = axis(backdrop_y);
    torus_u = axis(torus_u);
    torus_v = axis(torus_v);
    cube = axis(cube);
    cube_border = axis(cube_border);
    sphere = points > others() ? int(points - others()) : 1;
  }
  std::size_t others() const {  // all but the sphere
    return std::size_t(backdrop_x) * backdrop_y + std::size_t(torus_u) * torus_v + 5 * 6 * std::size_t(cube) * cube;
  }
  std::size_t points() const { return others() + std::size_t(sphere); }
};

Rgba8 hue(double t) {  // t in [0, 1): a saturated colour wheel
  auto ch = [&](double o) {
    double v = std::fabs(std::fmod(t * 6.0 + o, 6.0) - 3.0) - 1.0;
    return std::uint8_t(40 + 200 * std::fmin(1.0, std::fmax(0.0, v)));
  };
  return pack_rgba(ch(0.0), ch(4.0), ch(2.0));
}

void backdrop(Builder& s, const Sampling& n) {  // 800 x 450 grid at z = -0.3: checker tiles with a gradient
  const int nx = n.backdrop_x, ny = n.backdrop_y;
  const double w = 1.0, h = 0.5625, hx = w / nx;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const double x = -w / 2 + (i + 0.5) * hx, y = -h / 2 + (j + 0.5) * hx;
      const bool dark = ((i * 16 / nx) + (j * 16 / nx)) % 2;  // 16 tiles across: 50 samples at scale 1
      const std::uint8_t g = std::uint8_t(60 + 120 * j / ny);
      s.add(x, y, -0.30, dark ? pack_rgba(30, 40, std::uint8_t(g / 2 + 40)) : pack_rgba(200, g, 90), kCover * hx);
    }
}

// The moving parts. Each generator adds its part's points with what never moves (colour,
// radius, the coordinates its motion leaves alone) and fills the table DefaultScene::at moves
// them by; the moving coordinates are left 0 for at() to write.
struct Sphere {
  double R = 0.14, cx = -0.18, cy = 0.03;
  static double centre_z(double time) { return 0.16 + 0.08 * std::sin(time * 1.3); }
};

void sphere(Builder& s, const Sampling& sampling, std::vector<double>& dz) {  // Fibonacci sphere, striped like a beach ball
  const int n = sampling.sphere;
  const Sphere sp;
  const double golden = M_PI * (3.0 - std::sqrt(5.0)), h = std::sqrt(4 * M_PI * sp.R * sp.R / n);
  dz.resize(std::size_t(n));
  for (int i = 0; i < n; ++i) {
    const double y = 1.0 - 2.0 * (i + 0.5) / n, r = std::sqrt(1.0 - y * y), phi = golden * i;
    const double x = r * std::cos(phi), z = r * std::sin(phi);
    const double lon = std::atan2(z, x) + M_PI;
    const int stripe = int(lon / (2 * M_PI) * 8) % 8;
    const Rgba8 c = std::fabs(y) > 0.92 ? pack_rgba(240, 240, 240) : hue(stripe / 8.0);
    dz[std::size_t(i)] = sp.R * z;  // depth about the centre, which moves
    s.add(sp.cx + sp.R * x, sp.cy + sp.R * y, 0.0, c, kCover * h);
  }
}

struct Torus {  // through the ZPP, its ring tilted towards the viewer, turning about its axis
  double R = 0.13, r = 0.04, cx = 0.2, cy = 0.02, tilt = 1.1;
  static double spin(double time) { return 0.4 * time; }
};

// nu x nv samples: around the ring (i), around the tube (j); per j its distance from the axis
// and its height, which the turn keeps.
void torus(Builder& s, const Sampling& sampling, std::vector<double>& ring, std::vector<double>& height) {
  const int nu = sampling.torus_u, nv = sampling.torus_v;
  const Torus to;
  ring.resize(std::size_t(nv));
  height.resize(std::size_t(nv));
  for (int j = 0; j < nv; ++j) {
    const double v = 2 * M_PI * j / nv;
    ring[std::size_t(j)] = to.R + to.r * std::cos(v);
    height[std::size_t(j)] = to.r * std::sin(v);
  }
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      const double h = std::fmax(2 * M_PI * ring[std::size_t(j)] / nu, 2 * M_PI * to.r / nv);
      s.add(0.0, 0.0, 0.0, hue(double(i) / nu), kCover * h);
    }
}

constexpr int kCubes = DefaultScene::kCubes;
double cube_centre_x(int c, double time) { return -0.4 + 0.2 * c + 0.03 * std::sin(time + c); }

// Five cubes from the front (left) to the back (right), sliding across; dx: one cube's
// samples' x about its centre (every cube alike).
void cubes(Builder& s, const Sampling& sampling, std::vector<double>& dx) {
  const int n = sampling.cube, e = sampling.cube_border;
  const double side = 0.07, hx = side / n;
  dx.clear();
  for (int c = 0; c < kCubes; ++c) {
    const double cy = -0.2, cz = 0.25 - 0.125 * c;
    const Rgba8 col = hue(0.1 + 0.18 * c);
    const Rgba8 dark = pack_rgba(red(col) / 2, green(col) / 2, blue(col) / 2);
    for (int f = 0; f < 6; ++f)
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          const double a = -side / 2 + (i + 0.5) * hx, b = -side / 2 + (j + 0.5) * hx, o = side / 2 * (f % 2 ? 1 : -1);
          double p[3];
          const int axis = f / 2;
          p[axis] = o;
          p[(axis + 1) % 3] = a;
          p[(axis + 2) % 3] = b;
          const bool edge = i < e || j < e || i >= n - e || j >= n - e;
          if (c == 0) dx.push_back(p[0]);
          s.add(0.0, cy + p[1], cz + p[2], edge ? dark : col, kCover * hx);
        }
  }
}

}  // namespace

DefaultScene::DefaultScene(std::size_t points) {
  const Sampling n(points);
  Builder s;
  s.cloud.reserve(n.points());
  s.cloud.color.reserve(n.points());
  s.cloud.radius.reserve(n.points());
  backdrop(s, n);
  sphere_begin_ = s.cloud.size();
  sphere(s, n, sphere_dz_);
  torus_begin_ = s.cloud.size();
  torus_u_ = n.torus_u;
  torus(s, n, torus_ring_, torus_z_);
  cubes_begin_ = s.cloud.size();
  cubes(s, n, cube_dx_);
  s.cloud.has_file_color = true;
  rest_ = std::move(s.cloud);
  at(0.0, rest_);  // the moving coordinates at time 0 (at's copy of rest_ into itself is a no-op)
}

void DefaultScene::at(double time, PointCloud& out) const {
  out = rest_;  // copy assignment: the buffers of an earlier frame are reused
  const double cz = sphere_z(time);
  for (std::size_t k = 0; k < sphere_dz_.size(); ++k) out.z[sphere_begin_ + k] = float(cz + sphere_dz_[k]);

  const Torus to;
  const double ct = std::cos(to.tilt), st = std::sin(to.tilt);
  const std::size_t nv = torus_ring_.size();
  for (int i = 0; i < torus_u_; ++i) {
    const auto [cu, su] = torus_turn(i, time);
    const std::size_t row = torus_begin_ + std::size_t(i) * nv;
    for (std::size_t j = 0; j < nv; ++j) {
      const double x = torus_ring_[j] * cu, y = torus_ring_[j] * su, z = torus_z_[j];
      out.x[row + j] = float(to.cx + x);
      out.y[row + j] = float(to.cy + (y * ct - z * st));
      out.z[row + j] = float(y * st + z * ct);
    }
  }

  for (int c = 0; c < kCubes; ++c) {
    const double cx = cube_x(c, time);
    const std::size_t first = cubes_begin_ + std::size_t(c) * cube_dx_.size();
    for (std::size_t k = 0; k < cube_dx_.size(); ++k) out.x[first + k] = float(cx + cube_dx_[k]);
  }
}

DefaultScene::Parts DefaultScene::parts() const {
  const Torus to;
  Parts p;
  p.sphere_begin = sphere_begin_;
  p.torus_begin = torus_begin_;
  p.cubes_begin = cubes_begin_;
  p.torus_u = torus_u_;
  p.sphere_dz = &sphere_dz_;
  p.torus_ring = &torus_ring_;
  p.torus_height = &torus_z_;
  p.cube_dx = &cube_dx_;
  p.torus_cx = to.cx;
  p.torus_cy = to.cy;
  p.cos_tilt = std::cos(to.tilt);
  p.sin_tilt = std::sin(to.tilt);
  return p;
}

double DefaultScene::sphere_z(double time) { return Sphere::centre_z(time); }

std::array<double, 2> DefaultScene::torus_turn(int i, double time) const {
  const double u = 2 * M_PI * i / torus_u_, spin = Torus::spin(time);
  return {std::cos(u + spin), std::sin(u + spin)};
}

double DefaultScene::cube_x(int c, double time) { return cube_centre_x(c, time); }

PointCloud DefaultScene::at(double time) const {
  PointCloud out;
  at(time, out);
  return out;
}

PointCloud default_scene(double time) { return default_scene(time, kDefaultScenePoints); }

PointCloud default_scene(double time, std::size_t points) { return DefaultScene(points).at(time); }

}  // namespace px
