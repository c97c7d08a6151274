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
    case ColorMode::Classification: return "classification";
    case ColorMode::Return: return "return";
  }
  return "auto";
}

std::optional<ColorMode> parse_color_mode(std::string_view name) {
  for (ColorMode m : {ColorMode::Auto, ColorMode::Rgb, ColorMode::Elevation, ColorMode::Intensity, ColorMode::Normal,
                      ColorMode::Classification, ColorMode::Return})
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
    case ColorMode::Classification:
      if (c.classification.size() != c.size() || c.size() == 0)
        return Status::error(std::string("colour mode classification needs LAS classes, and the cloud has none (auto would colour it by ") +
                             color_mode_name(choose_color(c, ColorMode::Auto).value()) + ")");
      return requested;
    case ColorMode::Return:
      if (c.return_number.size() != c.size() || c.return_count.size() != c.size() || c.size() == 0)
        return Status::error(std::string("colour mode return needs LAS return numbers, and the cloud has none (auto would colour it by ") +
                             color_mode_name(choose_color(c, ColorMode::Auto).value()) + ")");
      return requested;
    case ColorMode::Elevation:
    case ColorMode::Normal:
      return requested;
  }
  return requested;
}

Rgba8 class_color(std::uint8_t c) {
  // Potree's ClassificationScheme DEFAULT (src/materials/ClassificationScheme.js), its
  // fractions times 255, rounded: 0.5 -> 128, 0.63 -> 161, 0.32 -> 82, 0.18 -> 46, 0.8 -> 204,
  // 0.6 -> 153, 0.66 -> 168, 0.3 -> 77.
  constexpr Rgba8 kGrey = pack_rgba(128, 128, 128), kYellow = pack_rgba(255, 255, 0), kDefault = pack_rgba(77, 153, 153);
  static constexpr Rgba8 kTable[23] = {
      kGrey,                   // 0 never classified
      kGrey,                   // 1 unclassified
      pack_rgba(161, 82, 46),  // 2 ground
      pack_rgba(0, 255, 0),    // 3 low vegetation
      pack_rgba(0, 204, 0),    // 4 medium vegetation
      pack_rgba(0, 153, 0),    // 5 high vegetation
      pack_rgba(255, 168, 0),  // 6 building
      pack_rgba(255, 0, 255),  // 7 low point (noise)
      kDefault,                // 8 reserved
      pack_rgba(0, 0, 255),    // 9 water
      kYellow,                 // 10 rail
      kYellow,                 // 11 road surface
      kDefault,                // 12 reserved
      kYellow,                 // 13 wire guard (shield)
      kYellow,                 // 14 wire conductor (phase)
      kYellow,                 // 15 transmission tower
      kYellow,                 // 16 wire-structure connector
      kYellow,                 // 17 bridge deck
      kYellow,                 // 18 high noise
      kYellow,                 // 19 overhead structure (LAS 1.4 R15)
      kYellow,                 // 20 ignored ground
      kYellow,                 // 21 snow
      kYellow,                 // 22 temporal exclusion
  };
  return c < 23 ? kTable[c] : kDefault;
}

ReturnKind return_kind(std::uint8_t number, std::uint8_t count) {
  if (number == 0 || count == 0 || number > count) return ReturnKind::Unset;
  if (count == 1) return ReturnKind::Single;
  if (number == 1) return ReturnKind::First;
  return number == count ? ReturnKind::Last : ReturnKind::Intermediate;
}

Rgba8 return_color(ReturnKind k) {
  switch (k) {
    case ReturnKind::Single: return pack_rgba(255, 215, 0);        // yellow
    case ReturnKind::First: return pack_rgba(220, 40, 40);         // red
    case ReturnKind::Intermediate: return pack_rgba(40, 190, 70);  // green
    case ReturnKind::Last: return pack_rgba(40, 100, 240);         // blue
    case ReturnKind::Unset: return pack_rgba(128, 128, 128);         // grey
  }
  return pack_rgba(128, 128, 128);
}

void shade_by_class(PointCloud& c) {
  c.color.resize(c.size());
  for (std::size_t i = 0; i < c.size(); ++i) c.color[i] = class_color(c.classification[i]);
  c.categorical_color = true;
}

void shade_by_return(PointCloud& c) {
  c.color.resize(c.size());
  for (std::size_t i = 0; i < c.size(); ++i) c.color[i] = return_color(return_kind(c.return_number[i], c.return_count[i]));
  c.categorical_color = true;
}

Status filter_classes(PointCloud& c, const std::vector<std::uint8_t>& keep, const std::vector<std::uint8_t>& drop) {
  if (keep.empty() && drop.empty()) return ok_status();
  if (c.classification.size() != c.size() || c.size() == 0)
    return Status::error("classes are kept or dropped by the LAS classification, and the cloud has none");
  bool wanted[256];
  std::fill(wanted, wanted + 256, keep.empty());
  for (const std::uint8_t k : keep) wanted[k] = true;
  for (const std::uint8_t k : drop) wanted[k] = false;
  std::vector<std::uint8_t> mask(c.size());
  std::size_t count[256] = {};
  for (std::size_t i = 0; i < c.size(); ++i) {
    mask[i] = wanted[c.classification[i]];
    ++count[c.classification[i]];
  }
  if (std::find(mask.begin(), mask.end(), std::uint8_t(1)) == mask.end()) {
    std::string present;
    for (int k = 0; k < 256; ++k)
      if (count[k]) present += (present.empty() ? "" : ", ") + std::to_string(k);
    return Status::error("no point is left of the classes kept (the cloud's classes: " + present + ")");
  }
  keep_points(c, mask);
  return ok_status();
}

void orient_up(PointCloud& c, Axis up) {
  if (up == Axis::Y) return;
  c.quantization.reset();  // it describes the file's axes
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
  c.categorical_color = false;  // (shade_by_class and shade_by_return set it)
  const bool need_normals = mode == ColorMode::Elevation || mode == ColorMode::Normal;
  const bool need_radius = c.radius.size() != c.size() && (want_radius || need_normals);
  if (c.size() < 2) {
    if (need_radius) c.radius.assign(c.size(), 0.0f);
    if (need_normals) c.color.assign(c.size(), pack_rgba(200, 200, 200));
    if (mode == ColorMode::Intensity) shade_by_intensity(c);
    if (mode == ColorMode::Classification) shade_by_class(c);
    if (mode == ColorMode::Return) shade_by_return(c);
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
  if (mode == ColorMode::Classification) shade_by_class(c);
  if (mode == ColorMode::Return) shade_by_return(c);
  return mode;
}

StatusOr<ColorUse> apply_color_policy(PointCloud& c, const ColorPolicy& policy) {
  ColorUse use;
  PX_RETURN_IF_ERROR(filter_classes(c, policy.classes, policy.drop_classes));
  use.up = policy.up.value_or(c.up);
  orient_up(c, use.up);
  c.up = Axis::Y;  // turned: applying the policy again with the file's up changes nothing
  PX_ASSIGN_OR_RETURN(use.mode, complete_attributes(c, policy.mode, use.up != Axis::Y, policy.radius));
  return use;
}

}  // namespace px
