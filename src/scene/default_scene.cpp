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

Rgba8 hue(double t) {  // t in [0, 1): a saturated colour wheel
  auto ch = [&](double o) {
    double v = std::fabs(std::fmod(t * 6.0 + o, 6.0) - 3.0) - 1.0;
    return std::uint8_t(40 + 200 * std::fmin(1.0, std::fmax(0.0, v)));
  };
  return pack_rgba(ch(0.0), ch(4.0), ch(2.0));
}

void backdrop(Builder& s) {  // 800 x 450 grid at z = -0.3: checker tiles with a gradient
  const int nx = 800, ny = 450;
  const double w = 1.0, h = 0.5625, hx = w / nx;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const double x = -w / 2 + (i + 0.5) * hx, y = -h / 2 + (j + 0.5) * hx;
      const bool dark = ((i / 50) + (j / 50)) % 2;
      const std::uint8_t g = std::uint8_t(60 + 120 * j / ny);
      s.add(x, y, -0.30, dark ? pack_rgba(30, 40, std::uint8_t(g / 2 + 40)) : pack_rgba(200, g, 90), kCover * hx);
    }
}

void sphere(Builder& s, double time) {  // Fibonacci sphere, striped like a beach ball
  const int n = 300000;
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

void torus(Builder& s, double time) {  // through the ZPP, its ring tilted towards the viewer
  const int nu = 600, nv = 400;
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

void cubes(Builder& s, double time) {  // five cubes from the front (left) to the back (right)
  const int n = 60;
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
          const bool edge = i < 3 || j < 3 || i >= n - 3 || j >= n - 3;
          s.add(cx + p[0], cy + p[1], cz + p[2], edge ? dark : col, kCover * hx);
        }
  }
}

}  // namespace

PointCloud default_scene(double time) {
  Builder s;
  s.cloud.reserve(1008000);
  backdrop(s);
  sphere(s, time);
  torus(s, time);
  cubes(s, time);
  s.cloud.has_file_color = true;
  return std::move(s.cloud);
}

}  // namespace px
