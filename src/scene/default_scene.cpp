#include <algorithm>
#include <cmath>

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

void sphere(Builder& s, const Sampling& sampling, double time) {  // Fibonacci sphere, striped like a beach ball
  const int n = sampling.sphere;
  const double R = 0.14, cx = -0.18, cy = 0.03, cz = 0.16 + 0.08 * std::sin(time * 1.3);
  const double golden = M_PI * (3.0 - std::sqrt(5.0)), h = std::sqrt(4 * M_PI * R * R / n);
  for (int i = 0; i < n; ++i) {
    const double y = 1.0 - 2.0 * (i + 0.5) / n, r = std::sqrt(1.0 - y * y), phi = golden * i;
    const double x = r * std::cos(phi), z = r * std::sin(phi);
    const double lon = std::atan2(z, x) + M_PI;
    const int stripe = int(lon / (2 * M_PI) * 8) % 8;
    const Rgba8 c = std::fabs(y) > 0.92 ? pack_rgba(240, 240, 240) : hue(stripe / 8.0);
    s.add(cx + R * x, cy + R * y, cz + R * z, c, kCover * h);
  }
}

void torus(Builder& s, const Sampling& sampling, double time) {  // through the ZPP, its ring tilted towards the viewer
  const int nu = sampling.torus_u, nv = sampling.torus_v;
  const double R = 0.13, r = 0.04, cx = 0.2, cy = 0.02, tilt = 1.1, spin = 0.4 * time;
  for (int i = 0; i < nu; ++i) {
    const double u = 2 * M_PI * i / nu;
    for (int j = 0; j < nv; ++j) {
      const double v = 2 * M_PI * j / nv;
      const double ring = R + r * std::cos(v);
      double x = ring * std::cos(u + spin), y = ring * std::sin(u + spin), z = r * std::sin(v);
      const double yt = y * std::cos(tilt) - z * std::sin(tilt), zt = y * std::sin(tilt) + z * std::cos(tilt);
      const double h = std::fmax(2 * M_PI * ring / nu, 2 * M_PI * r / nv);
      s.add(cx + x, cy + yt, zt, hue(double(i) / nu), kCover * h);
    }
  }
}

void cubes(Builder& s, const Sampling& sampling, double time) {  // five cubes from the front (left) to the back (right)
  const int n = sampling.cube, e = sampling.cube_border;
  const double side = 0.07, hx = side / n;
  for (int c = 0; c < 5; ++c) {
    const double cx = -0.4 + 0.2 * c + 0.03 * std::sin(time + c), cy = -0.2, cz = 0.25 - 0.125 * c;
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
          s.add(cx + p[0], cy + p[1], cz + p[2], edge ? dark : col, kCover * hx);
        }
  }
}

}  // namespace

PointCloud default_scene(double time) { return default_scene(time, kDefaultScenePoints); }

PointCloud default_scene(double time, std::size_t points) {
  const Sampling n(points);
  Builder s;
  s.cloud.reserve(n.points());
  s.cloud.color.reserve(n.points());
  s.cloud.radius.reserve(n.points());
  backdrop(s, n);
  sphere(s, n, time);
  torus(s, n, time);
  cubes(s, n, time);
  s.cloud.has_file_color = true;
  return std::move(s.cloud);
}

}  // namespace px
