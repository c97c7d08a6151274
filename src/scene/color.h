// How a cloud is coloured and which way is up, decided once per frame by the frame source
// (source/frame_source.h), so every consumer (render, eval, bench, a window) gets the same
// colours. docs/io-lod.md "Colour and up axis" has the rules with the commands.
//
// Up: scans come Z-up (LAS, most LiDAR) or Y-up (PLY, most meshes); PointCloud::up is the
// file format's (io sets Z for LAS), and a policy may name another. The cloud is turned so
// its up axis is the display's vertical axis y, by a right-handed rotation (orient_up), before
// anything else: the fit, the normals and the elevation ramp all see the turned cloud.
//
// Colour: auto takes the file's RGB where it has real colour, else its intensity, else
// elevation shading (shade_by_shape: a height ramp along up times Lambert shading). A channel
// that is the same for every point (all-zero RGB or intensity is common in LAS files) counts
// as none, so auto falls through it, and asking for it by name is an error. LiDAR's own
// colourings are asked for by name: classification (the ASPRS class in Potree's colours,
// kClassColors) and return (first, intermediate, last or single return of its pulse); both
// are palettes, so the cloud is marked categorical_color and a level of detail gives each
// cell its points' most common colour rather than their mean (lod/lod.h).
//
// Classes: a policy may keep only some classes, or drop some (--classes, --drop-classes),
// before anything else; the points of the others are removed from every column.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/point_cloud.h"
#include "core/status.h"

namespace px {

enum class ColorMode { Auto, Rgb, Elevation, Intensity, Normal, Classification, Return };
inline constexpr int kColorModes = 7;  // ColorMode's values, 0 to kColorModes - 1
// "auto", "rgb", "elevation", "intensity", "normal", "classification", "return"
const char* color_mode_name(ColorMode m);
std::optional<ColorMode> parse_color_mode(std::string_view name);
const char* axis_name(Axis a);  // "x", "y", "z"
std::optional<Axis> parse_axis(std::string_view name);

struct ColorPolicy {
  ColorMode mode = ColorMode::Auto;
  std::optional<Axis> up;  // empty: the file format's (PointCloud::up)
  // Class codes (0..255) whose points are kept (empty: every class) and those removed; either
  // needs PointCloud::classification.
  std::vector<std::uint8_t> classes{}, drop_classes{};
  // false: missing radii are left missing (FramePlacer::defer_radii: the level of detail
  // decides where they are needed), unless the colour mode estimates normals anyway.
  bool radius = true;
};

// What a policy did to a cloud: the colour mode auto resolved to, and the up axis turned to y.
struct ColorUse {
  ColorMode mode = ColorMode::Elevation;
  Axis up = Axis::Y;
};

// A per-point channel: absent (None), the same value at every point of a cloud of two or more
// (Constant: counts as none), or real (Varies).
enum class Channel { None, Constant, Varies };
Channel color_channel(const PointCloud& c);      // PointCloud::color (RGB; alpha not compared)
Channel intensity_channel(const PointCloud& c);  // PointCloud::intensity
// One line each for `parallax info` and errors: "varies", "constant (0,0,0): ignored", "none";
// the intensity's "varies (MIN..MAX)", "constant 0: ignored", "none".
std::string describe_color_channel(const PointCloud& c);
std::string describe_intensity_channel(const PointCloud& c);

// The colour mode that colours c: auto resolved as above, a named mode as it is; rgb or
// intensity without that channel (absent or constant), classification or return without
// the LAS column, is an error saying which.
StatusOr<ColorMode> choose_color(const PointCloud& c, ColorMode requested);

// Potree's classification colours (its ClassificationScheme DEFAULT, to 8 bits) for the ASPRS
// LAS 1.4 classes: 0 and 1 grey, 2 ground brown, 3/4/5 low/medium/high vegetation in three
// greens, 6 building orange, 7 low noise magenta, 9 water blue, 10, 11 and 13 to 22 yellow;
// every other code (8 and 12 reserved, 23..255) Potree's default teal.
Rgba8 class_color(std::uint8_t c);
// The return colours: single (the pulse's only return), first of several, intermediate, last
// of several; unset (a return number or count of 0, or a number past the count) grey.
enum class ReturnKind { Single, First, Intermediate, Last, Unset };
ReturnKind return_kind(std::uint8_t number, std::uint8_t count);
Rgba8 return_color(ReturnKind k);
// PointCloud::classification and return_number / return_count as those colours.
void shade_by_class(PointCloud& c);
void shade_by_return(PointCloud& c);

// Keeps the points whose class is in keep (all when keep is empty) and not in drop, in every
// column (core/point_cloud.h keep_points). An error when the cloud has no classification, or
// when no point remains (naming the classes present).
Status filter_classes(PointCloud& c, const std::vector<std::uint8_t>& keep, const std::vector<std::uint8_t>& drop);

// Turns the cloud (offsets, origin) so that `up` becomes +y, right-handed, exactly (axes are
// swapped and negated, nothing rounded): z up maps (x, y, z) to (x, z, -y) (a rotation of
// -90 degrees about x: east stays right, north goes away from the viewer, on -z); x up maps
// (x, y, z) to (-y, x, z) (+90 degrees about z); y up changes nothing.
void orient_up(PointCloud& c, Axis up);

// Intensity as grey: its 1st to 99th percentile mapped to 0..255 (clamped), or its whole
// range where those coincide. Needs PointCloud::intensity.
void shade_by_intensity(PointCloud& c);
// The estimated normal n as the colour (n + 1) / 2 (normals face the viewer, +z, so blue
// is at least half).
void shade_by_normal(PointCloud& c, const std::vector<std::array<float, 3>>& normals);

// Radius where missing (scene.h complete_attributes' rule) and colour by the chosen mode:
// rgb keeps the cloud's colour, elevation is shade_by_shape (along y), intensity
// shade_by_intensity, normal shade_by_normal, classification shade_by_class, return
// shade_by_return (these two set categorical_color). Returns the mode used. A cloud of one point
// gets radius 0 and, for elevation or normal, grey. The normals face the viewer (+z), or with
// face_up up (+y): a turned scan (a Z-up terrain) is a surface seen from above, edge-on to the
// viewer, where facing +z would flip its normals from point to point.
// want_radius false: radii are estimated only with normals (elevation, normal), which cost
// the same k-NN search.
StatusOr<ColorMode> complete_attributes(PointCloud& c, ColorMode mode, bool face_up = false, bool want_radius = true);

// The whole policy: filter_classes (where the policy names classes), orient_up (policy.up,
// else c.up), then complete_attributes(policy.mode), the normals facing up when the cloud
// was turned (up x or z).
StatusOr<ColorUse> apply_color_policy(PointCloud& c, const ColorPolicy& policy);

}  // namespace px
