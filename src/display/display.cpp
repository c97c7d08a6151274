#include "display/display.h"

#include <algorithm>
#include <climits>
#include <cstdint>
#include <fstream>
#include <sstream>

#include <glm/gtc/matrix_transform.hpp>
#include <nlohmann/json.hpp>

namespace px {

Display paper_display() { return Display{}; }

Status validate(const Display& d) {
  auto bad = [](const std::string& what) { return Status::error("display: " + what); };
  if (d.panel_px_x <= 0 || d.panel_px_y <= 0) return bad("panel_px must be positive");
  if (d.lens_px_x <= 0 || d.lens_px_y <= 0) return bad("lens_px must be positive");
  // Every pixel index, view count and image size then fits an int with room (and a render's
  // images fit in memory: 1 GB per panel-sized image at the limit).
  if (d.panel_px_x > kMaxPanelSide || d.panel_px_y > kMaxPanelSide ||
      std::int64_t(d.panel_px_x) * d.panel_px_y > kMaxPanelPixels)
    return bad("panel_px (" + std::to_string(d.panel_px_x) + "x" + std::to_string(d.panel_px_y) + ") is too large (at most " +
               std::to_string(kMaxPanelSide) + " per side and " + std::to_string(kMaxPanelPixels) + " pixels)");
  if (d.lens_px_x > d.panel_px_x || d.lens_px_y > d.panel_px_y)
    return bad("lens_px (" + std::to_string(d.lens_px_x) + "x" + std::to_string(d.lens_px_y) + ", " +
               std::to_string(std::int64_t(d.lens_px_x) * d.lens_px_y) + " views) is larger than the panel (" +
               std::to_string(d.panel_px_x) + "x" + std::to_string(d.panel_px_y) + "): not one whole lens");
  if (!(d.fov_deg > 0.0) || !(d.fov_deg < 180.0)) return bad("fov_deg must be in (0, 180)");
  if (!(d.viewing_distance_m > 0.0)) return bad("viewing_distance_m must be positive (or null for infinite)");
  if (!d.infinite_distance() && d.viewing_distance_m <= 2 * kNearPlaneM)
    return bad("viewing_distance_m must exceed " + std::to_string(2 * kNearPlaneM) + " m");
  if (!(d.panel_width_m > 0.0) || std::isinf(d.panel_width_m)) return bad("panel_width_m must be positive and finite");
  // Far below any display's pixel, and it keeps subsamples per metre a finite float.
  if (d.pixel_pitch_m() < kMinPixelPitchM)
    return bad("panel_width_m gives a pixel pitch under " + std::to_string(kMinPixelPitchM * 1e6) + " um");
  const Tile& t = d.tile;
  if (t.of_x < 1 || t.of_y < 1 || t.of_x > kMaxWallPanels || t.of_y > kMaxWallPanels)
    return bad("tile \"of\" [" + std::to_string(t.of_x) + ", " + std::to_string(t.of_y) + "] must be 1 to " +
               std::to_string(kMaxWallPanels) + " panels a side");
  if (t.at_x < 0 || t.at_y < 0 || t.at_x >= t.of_x || t.at_y >= t.of_y)
    return bad("tile \"at\" [" + std::to_string(t.at_x) + ", " + std::to_string(t.at_y) + "] is outside its " +
               std::to_string(t.of_x) + " x " + std::to_string(t.of_y) + " wall (columns 0.." + std::to_string(t.of_x - 1) +
               ", rows 0.." + std::to_string(t.of_y - 1) + ")");
  for (const double g : {t.gap_x_m, t.gap_y_m})  // (a gap wider than ten panels is no bezel: a typo)
    if (!(g >= 0.0) || !(g <= 10.0 * std::max(d.zpp_width_m(), d.zpp_height_m())))
      return bad("tile \"gap_m\" " + std::to_string(g) + " must be 0 or more metres, and at most ten panels");
  if (!t.alone() && (d.panel_px_x % d.lens_px_x != 0 || d.panel_px_y % d.lens_px_y != 0))
    return bad("a tile's panel_px (" + std::to_string(d.panel_px_x) + "x" + std::to_string(d.panel_px_y) +
               ") must hold whole lenses of lens_px (" + std::to_string(d.lens_px_x) + "x" + std::to_string(d.lens_px_y) +
               "), or the wall's lens grid breaks at its borders");
  return ok_status();
}

StatusOr<Display> parse_display_json(const std::string& text, const std::string& source) {
  using nlohmann::json;
  json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return Status::error(source + ": not valid JSON");
  if (!j.is_object()) return Status::error(source + ": expected a JSON object");
  Display d;
  auto fail = [&](const std::string& what) { return Status::error(source + ": " + what); };
  // Every key display_to_json writes is known (so a report's "display" reads back); any other
  // is an error naming it, not a setting silently ignored (a misspelt "fov" say).
  static constexpr const char* kKeys[] = {"panel_px", "lens_px", "views", "lenses", "fov_deg", "viewing_distance_m", "panel_width_m", "tile"};
  for (const auto& [key, value] : j.items())
    if (std::find(std::begin(kKeys), std::end(kKeys), key) == std::end(kKeys))
      return fail("unknown key \"" + key + "\" (known: panel_px, lens_px, views, lenses, fov_deg, viewing_distance_m, panel_width_m, tile)");
  auto read_pair_in = [&](const json& o, const std::string& key, int& x, int& y, bool required) -> Status {
    if (!o.contains(key)) return required ? fail("missing \"" + key + "\"") : ok_status();
    const json& v = o[key];
    if (!v.is_array() || v.size() != 2 || !v[0].is_number_integer() || !v[1].is_number_integer())
      return fail("\"" + key + "\" must be an array of two integers");
    for (const json& e : v)  // get<int>() would wrap a larger one silently (2^32 + 5 -> 5)
      if (e.is_number_unsigned() ? e.get<std::uint64_t>() > std::uint64_t(INT_MAX)
                                 : (e.get<std::int64_t>() < INT_MIN || e.get<std::int64_t>() > INT_MAX))
        return fail("\"" + key + "\" holds " + e.dump() + ", out of range");
    x = v[0].get<int>();
    y = v[1].get<int>();
    return ok_status();
  };
  auto read_pair = [&](const char* key, int& x, int& y, bool required) { return read_pair_in(j, key, x, y, required); };
  auto read_number = [&](const char* key, double& out) -> Status {
    if (!j.contains(key)) return fail(std::string("missing \"") + key + "\"");
    if (!j[key].is_number()) return fail(std::string("\"") + key + "\" must be a number");
    out = j[key].get<double>();
    return ok_status();
  };
  PX_RETURN_IF_ERROR(read_pair("panel_px", d.panel_px_x, d.panel_px_y, true));
  PX_RETURN_IF_ERROR(read_pair("lens_px", d.lens_px_x, d.lens_px_y, true));
  int vx = d.lens_px_x, vy = d.lens_px_y;
  PX_RETURN_IF_ERROR(read_pair("views", vx, vy, false));
  if (vx != d.lens_px_x || vy != d.lens_px_y)
    return fail("\"views\" must equal \"lens_px\" (one view per pixel under a lens)");
  int lx = 0, ly = 0;  // written by display_to_json: the whole lenses panel_px and lens_px make
  PX_RETURN_IF_ERROR(read_pair("lenses", lx, ly, false));
  if (j.contains("lenses") && d.lens_px_x > 0 && d.lens_px_y > 0 && (lx != d.lenses_x() || ly != d.lenses_y()))
    return fail("\"lenses\" must be the whole lenses \"panel_px\" and \"lens_px\" make (" + std::to_string(d.lenses_x()) + ", " +
                std::to_string(d.lenses_y()) + ")");
  PX_RETURN_IF_ERROR(read_number("fov_deg", d.fov_deg));
  if (!j.contains("viewing_distance_m")) return fail("missing \"viewing_distance_m\" (a number, or null for infinite)");
  if (j["viewing_distance_m"].is_null()) d.viewing_distance_m = std::numeric_limits<double>::infinity();
  else PX_RETURN_IF_ERROR(read_number("viewing_distance_m", d.viewing_distance_m));
  PX_RETURN_IF_ERROR(read_number("panel_width_m", d.panel_width_m));
  if (j.contains("tile")) {
    const json& t = j["tile"];
    if (!t.is_object()) return fail("\"tile\" must be an object {\"of\": [C, R], \"at\": [c, r]}");
    for (const auto& [key, value] : t.items())
      if (key != "of" && key != "at" && key != "gap_m") return fail("unknown key \"tile." + key + "\" (known: of, at, gap_m)");
    PX_RETURN_IF_ERROR(read_pair_in(t, "of", d.tile.of_x, d.tile.of_y, true));
    PX_RETURN_IF_ERROR(read_pair_in(t, "at", d.tile.at_x, d.tile.at_y, true));
    if (t.contains("gap_m")) {  // one number for both, or [across, down]
      const json& g = t["gap_m"];
      if (g.is_number()) {
        d.tile.gap_x_m = d.tile.gap_y_m = g.get<double>();
      } else if (g.is_array() && g.size() == 2 && g[0].is_number() && g[1].is_number()) {
        d.tile.gap_x_m = g[0].get<double>();
        d.tile.gap_y_m = g[1].get<double>();
      } else {
        return fail("\"tile.gap_m\" must be a number or an array of two (metres between panels, across and down)");
      }
    }
  }
  Status s = validate(d);
  if (!s.ok()) return fail(s.message().substr(std::string("display: ").size()));
  return d;
}

StatusOr<Display> load_display(const std::string& preset_or_path) {
  if (preset_or_path == "paper") return paper_display();
  std::ifstream in(preset_or_path, std::ios::binary);
  if (!in) return Status::error(preset_or_path + ": cannot open display description (presets: paper)");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_display_json(ss.str(), preset_or_path);
}

std::string display_to_json(const Display& d) {
  nlohmann::json j;
  j["panel_px"] = {d.panel_px_x, d.panel_px_y};
  j["lens_px"] = {d.lens_px_x, d.lens_px_y};
  j["views"] = {d.views_x(), d.views_y()};
  j["lenses"] = {d.lenses_x(), d.lenses_y()};
  j["fov_deg"] = d.fov_deg;
  j["viewing_distance_m"] = d.infinite_distance() ? nlohmann::json(nullptr) : nlohmann::json(d.viewing_distance_m);
  j["panel_width_m"] = d.panel_width_m;
  if (!d.tile.alone()) {
    j["tile"] = {{"of", {d.tile.of_x, d.tile.of_y}}, {"at", {d.tile.at_x, d.tile.at_y}}};
    if (d.tile.gap_x_m != 0 || d.tile.gap_y_m != 0) j["tile"]["gap_m"] = {d.tile.gap_x_m, d.tile.gap_y_m};
  }
  return j.dump();
}

Projection project(const Display& d, ViewId view, double X, double Y, double Z) {
  Projection p;
  if (d.infinite_distance()) {
    p.m = 1.0;
    p.q = -Z;
    p.visible = true;
  } else {
    const double D = d.viewing_distance_m;
    const double z = D - Z;  // distance from the camera plane along the view axis
    p.visible = z > kNearPlaneM;
    if (!p.visible) return p;
    p.m = D / z;
    p.q = -Z * p.m;
  }
  const double xs = X * p.m + d.slope_x(view.a) * p.q;
  const double ys = Y * p.m + d.slope_y(view.b) * p.q;
  p.u = ((xs - d.tile_x_m()) / d.zpp_width_m() + 0.5) * d.lenses_x();
  p.v = (0.5 - (ys - d.tile_y_m()) / d.zpp_height_m()) * d.lenses_y();
  return p;
}

glm::dmat4 view_projection(const Display& d, ViewId view, double near_m, double far_m) {
  const double W = d.zpp_width_m(), H = d.zpp_height_m();
  const double sx = d.slope_x(view.a), sy = d.slope_y(view.b);
  if (!d.infinite_distance()) {
    // Off-axis frustum: the ZPP rectangle seen from the camera at t = (sx D, sy D, D),
    // scaled to the near plane (paper eq. 2 after the shear of eq. 1).
    const double D = d.viewing_distance_m;
    const double tx = sx * D, ty = sy * D, k = near_m / D;
    // (A tile's rectangle is its part of the wall's ZPP, centred at (ox, oy).)
    const double ox = d.tile_x_m(), oy = d.tile_y_m();
    glm::dmat4 proj = glm::frustum((ox - W / 2 - tx) * k, (ox + W / 2 - tx) * k, (oy - H / 2 - ty) * k,
                                   (oy + H / 2 - ty) * k, near_m, far_m);
    return proj * glm::translate(glm::dmat4(1.0), glm::dvec3(-tx, -ty, -D));
  }
  // Parallel array: x_s = X - sx Z, y_s = Y - sy Z; depth -Z mapped from [near, far] to [-1, 1];
  // a tile's x_s and y_s about its centre.
  glm::dmat4 m(0.0);  // column-major: m[col][row]
  m[0][0] = 2.0 / W;
  m[2][0] = -2.0 * sx / W;
  m[3][0] = -2.0 * d.tile_x_m() / W;
  m[1][1] = 2.0 / H;
  m[2][1] = -2.0 * sy / H;
  m[3][1] = -2.0 * d.tile_y_m() / H;
  m[2][2] = -2.0 / (far_m - near_m);
  m[3][2] = -(far_m + near_m) / (far_m - near_m);
  m[3][3] = 1.0;
  return m;
}

StatusOr<Display> with_view_size(const Display& d, int w, int h) {
  const std::string size = std::to_string(w) + "x" + std::to_string(h);
  if (w < 1 || h < 1) return Status::error(size + ": expected positive WxH, e.g. 480x270");
  if (std::int64_t(w) * d.lens_px_x > kMaxPanelSide * 16 || std::int64_t(h) * d.lens_px_y > kMaxPanelSide * 16)
    return Status::error(size + ": too large for this display's " + std::to_string(d.lens_px_x) + "x" +
                         std::to_string(d.lens_px_y) + " views");
  Display out = d;
  out.panel_width_m = d.zpp_width_m();
  out.panel_px_x = w * d.lens_px_x;
  out.panel_px_y = h * d.lens_px_y;
  return out;
}

std::vector<ViewId> all_views(const Display& d) {
  std::vector<ViewId> v;
  v.reserve(std::size_t(d.view_count()));
  for (int b = 0; b < d.views_y(); ++b)
    for (int a = 0; a < d.views_x(); ++a) v.push_back({a, b});
  return v;
}

}  // namespace px
