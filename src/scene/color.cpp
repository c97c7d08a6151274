#include "scene/color.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "scene/neighbors.h"
#include "scene/scene.h"

namespace px {

const char* color_mode_name(ColorMode m) {
  switch (m) {
    case ColorMode::Auto: return "auto";
    case ColorMode::Rgb: return "rgb";
    case ColorMode::Elevation: return "elevation";
    case ColorMode::Intensity: return "intensity";
    case ColorMode::Normal: return "normal";
  }
  return "auto";
}

std::optional<ColorMode> parse_color_mode(std::string_view name) {
  for (ColorMode m : {ColorMode::Auto, ColorMode::Rgb, ColorMode::Elevation, ColorMode::Intensity, ColorMode::Normal})
    if (name == color_mode_name(m)) return m;
  return std::nullopt;
}

const char* axis_name(Axis a) { return a == Axis::X ? "x" : a == Axis::Y ? "y" : "z"; }

std::optional<Axis> parse_axis(std::string_view name) {
  if (name == "x") return Axis::X;
  if (name == "y") return Axis::Y;
  if (name == "z") return Axis::Z;
  return std::nullopt;
}

namespace {

constexpr Rgba8 kRgbMask = 0x00FFFFFF;

template <typename T, typename Eq>
Channel channel_of(const std::vector<T>& v, std::size_t n, Eq eq) {
  if (n == 0 || v.size() != n) return Channel::None;
  if (n < 2) return Channel::Varies;  // one point: nothing to be constant over
  for (std::size_t i = 1; i < n; ++i)
    if (!eq(v[i], v[0])) return Channel::Varies;
  return Channel::Constant;
}

std::string number(float v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", double(v));
  return b;
}

}  // namespace

Channel color_channel(const PointCloud& c) {
  return channel_of(c.color, c.size(), [](Rgba8 a, Rgba8 b) { return (a & kRgbMask) == (b & kRgbMask); });
}

Channel intensity_channel(const PointCloud& c) {
  return channel_of(c.intensity, c.size(), [](float a, float b) { return a == b; });
}

std::string describe_color_channel(const PointCloud& c) {
  switch (color_channel(c)) {
    case Channel::None: return "none";
    case Channel::Varies: return "varies";
    case Channel::Constant: {
      const Rgba8 v = c.color[0];
      return "constant (" + std::to_string(red(v)) + "," + std::to_string(green(v)) + "," + std::to_string(blue(v)) +
             "): ignored";
    }
  }
  return "none";
}

std::string describe_intensity_channel(const PointCloud& c) {
  switch (intensity_channel(c)) {
    case Channel::None: return "none";
    case Channel::Constant: return "constant " + number(c.intensity[0]) + ": ignored";
    case Channel::Varies: {
      const auto [lo, hi] = std::minmax_element(c.intensity.begin(), c.intensity.end());
      return "varies (" + number(*lo) + ".." + number(*hi) + ")";
    }
  }
  return "none";
}

StatusOr<ColorMode> choose_color(const PointCloud& c, ColorMode requested) {
  const Channel rgb = color_channel(c), intensity = intensity_channel(c);
  switch (requested) {
    case ColorMode::Auto:
      if (rgb == Channel::Varies) return ColorMode::Rgb;
      if (intensity == Channel::Varies) return ColorMode::Intensity;
      return ColorMode::Elevation;
    case ColorMode::Rgb:
      if (rgb != Channel::Varies)
        return Status::error("colour mode rgb needs colour, and the cloud's colour is " + describe_color_channel(c) +
                             " (auto would colour it by " + color_mode_name(choose_color(c, ColorMode::Auto).value()) + ")");
      return requested;
    case ColorMode::Intensity:
      if (intensity != Channel::Varies)
        return Status::error("colour mode intensity needs an intensity, and the cloud's intensity is " +
                             describe_intensity_channel(c) + " (auto would colour it by " +
                             color_mode_name(choose_color(c, ColorMode::Auto).value()) + ")");
      return requested;
    case ColorMode::Elevation:
    case ColorMode::Normal:
      return requested;
  }
  return requested;
}

void orient_up(PointCloud& c, Axis up) {
  if (up == Axis::Y) return;
  if (up == Axis::Z) {  // (x, y, z) -> (x, z, -y)
    std::swap(c.y, c.z);
    for (float& v : c.z) v = -v;
    c.origin = {c.origin[0], c.origin[2], -c.origin[1]};
  } else {  // x up: (x, y, z) -> (-y, x, z)
    std::swap(c.x, c.y);
    for (float& v : c.x) v = -v;
    c.origin = {-c.origin[1], c.origin[0], c.origin[2]};
  }
}

void shade_by_intensity(PointCloud& c) {
  const std::size_t n = c.size();
  c.color.resize(n);
  if (n == 0) return;
  std::vector<float> sorted(c.intensity);
  const std::size_t at_lo = std::size_t(std::floor(0.01 * double(n - 1))), at_hi = std::size_t(std::ceil(0.99 * double(n - 1)));
  std::nth_element(sorted.begin(), sorted.begin() + std::ptrdiff_t(at_lo), sorted.end());
  float lo = sorted[at_lo];
  std::nth_element(sorted.begin(), sorted.begin() + std::ptrdiff_t(at_hi), sorted.end());
  float hi = sorted[at_hi];
  if (!(hi > lo)) {  // most points share one value: the whole range instead
    const auto [mn, mx] = std::minmax_element(c.intensity.begin(), c.intensity.end());
    lo = *mn;
    hi = *mx;
  }
  for (std::size_t i = 0; i < n; ++i) {
    const float t = hi > lo ? std::clamp((c.intensity[i] - lo) / (hi - lo), 0.0f, 1.0f) : 200.0f / 255.0f;
    const auto g = std::uint8_t(std::lround(255.0f * t));
    c.color[i] = pack_rgba(g, g, g);
  }
}

void shade_by_normal(PointCloud& c, const std::vector<std::array<float, 3>>& normals) {
  c.color.resize(c.size());
  auto ch = [](float v) { return std::uint8_t(std::lround(std::clamp((v + 1.0f) * 0.5f, 0.0f, 1.0f) * 255.0f)); };
  for (std::size_t i = 0; i < c.size(); ++i) c.color[i] = pack_rgba(ch(normals[i][0]), ch(normals[i][1]), ch(normals[i][2]));
}

StatusOr<ColorMode> complete_attributes(PointCloud& c, ColorMode requested, bool face_up, bool want_radius) {
  PX_ASSIGN_OR_RETURN(const ColorMode mode, choose_color(c, requested));
  const bool need_normals = mode == ColorMode::Elevation || mode == ColorMode::Normal;
  const bool need_radius = c.radius.size() != c.size() && (want_radius || need_normals);
  if (c.size() < 2) {
    if (need_radius) c.radius.assign(c.size(), 0.0f);
    if (need_normals) c.color.assign(c.size(), pack_rgba(200, 200, 200));
    if (mode == ColorMode::Intensity) shade_by_intensity(c);
    return mode;
  }
  if (need_radius || need_normals) {
    Neighborhoods nb = estimate_neighborhoods(c, kSpacingNeighbors, need_normals);
    if (need_radius) {
      c.radius.resize(c.size());
      for (std::size_t i = 0; i < c.size(); ++i) c.radius[i] = kRadiusPerSpacing * nb.spacing[i];
    }
    if (face_up)
      for (auto& n : nb.normal)
        if (n[1] < 0.0f) n = {-n[0], -n[1], -n[2]};
    if (mode == ColorMode::Elevation) shade_by_shape(c, nb.normal);
    if (mode == ColorMode::Normal) shade_by_normal(c, nb.normal);
  }
  if (mode == ColorMode::Intensity) shade_by_intensity(c);
  return mode;
}

StatusOr<ColorUse> apply_color_policy(PointCloud& c, const ColorPolicy& policy) {
  ColorUse use;
  use.up = policy.up.value_or(c.up);
  orient_up(c, use.up);
  c.up = Axis::Y;  // turned: applying the policy again with the file's up changes nothing
  PX_ASSIGN_OR_RETURN(use.mode, complete_attributes(c, policy.mode, use.up != Axis::Y, policy.radius));
  return use;
}

}  // namespace px
