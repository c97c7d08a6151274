#include "eval/chart.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "display/display.h"

namespace px {
namespace {

struct Glyph {
  char c;
  unsigned char rows[7];  // 5 bits each, bit 4 = leftmost column
};

constexpr Glyph kFont[] = {
    {'0', {0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E}}, {'1', {0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E}},
    {'2', {0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F}}, {'3', {0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E}},
    {'4', {0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02}}, {'5', {0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E}},
    {'6', {0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E}}, {'7', {0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08}},
    {'8', {0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E}}, {'9', {0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C}},
    {'.', {0, 0, 0, 0, 0, 0x0C, 0x0C}},                 {'-', {0, 0, 0, 0x1F, 0, 0, 0}},
    {':', {0, 0x0C, 0x0C, 0, 0x0C, 0x0C, 0}},           {'(', {0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02}},
    {')', {0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08}}, {'/', {0, 0x01, 0x02, 0x04, 0x08, 0x10, 0}},
    {',', {0, 0, 0, 0, 0x0C, 0x04, 0x08}},              {'=', {0, 0, 0x1F, 0, 0x1F, 0, 0}},
    {'+', {0, 0x04, 0x04, 0x1F, 0x04, 0x04, 0}},        {'_', {0, 0, 0, 0, 0, 0, 0x1F}},
    {'%', {0x18, 0x19, 0x02, 0x04, 0x08, 0x13, 0x03}},
    {'A', {0x0E, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11}}, {'B', {0x1E, 0x11, 0x11, 0x1E, 0x11, 0x11, 0x1E}},
    {'C', {0x0E, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0E}}, {'D', {0x1C, 0x12, 0x11, 0x11, 0x11, 0x12, 0x1C}},
    {'E', {0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x1F}}, {'F', {0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x10}},
    {'G', {0x0E, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0F}}, {'H', {0x11, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11}},
    {'I', {0x0E, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E}}, {'J', {0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0C}},
    {'K', {0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11}}, {'L', {0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1F}},
    {'M', {0x11, 0x1B, 0x15, 0x15, 0x11, 0x11, 0x11}}, {'N', {0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11}},
    {'O', {0x0E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E}}, {'P', {0x1E, 0x11, 0x11, 0x1E, 0x10, 0x10, 0x10}},
    {'Q', {0x0E, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0D}}, {'R', {0x1E, 0x11, 0x11, 0x1E, 0x14, 0x12, 0x11}},
    {'S', {0x0F, 0x10, 0x10, 0x0E, 0x01, 0x01, 0x1E}}, {'T', {0x1F, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04}},
    {'U', {0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E}}, {'V', {0x11, 0x11, 0x11, 0x11, 0x11, 0x0A, 0x04}},
    {'W', {0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0A}}, {'X', {0x11, 0x11, 0x0A, 0x04, 0x0A, 0x11, 0x11}},
    {'Y', {0x11, 0x11, 0x11, 0x0A, 0x04, 0x04, 0x04}}, {'Z', {0x1F, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1F}},
};

const Glyph* glyph(char c) {
  c = char(std::toupper(static_cast<unsigned char>(c)));
  for (const Glyph& g : kFont) if (g.c == c) return &g;
  return nullptr;
}

void fill_rect(Image<Rgba8>& img, int x0, int y0, int w, int h, Rgba8 c) {
  for (int y = std::max(0, y0); y < std::min(img.height, y0 + h); ++y)
    for (int x = std::max(0, x0); x < std::min(img.width, x0 + w); ++x) img.at(x, y) = c;
}

void line(Image<Rgba8>& img, int x0, int y0, int x1, int y1, Rgba8 c) {
  const int n = std::max(std::abs(x1 - x0), std::abs(y1 - y0));
  for (int i = 0; i <= n; ++i) {
    const int x = x0 + (n ? (x1 - x0) * i / n : 0), y = y0 + (n ? (y1 - y0) * i / n : 0);
    if (x >= 0 && y >= 0 && x < img.width && y < img.height) img.at(x, y) = c;
  }
}

int text_width(const std::string& s, int scale) { return int(s.size()) * 6 * scale; }

std::string fmt(double v, int decimals) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

const Rgba8 kBlack = pack_rgba(0, 0, 0), kWhite = pack_rgba(255, 255, 255), kGrey = pack_rgba(170, 170, 170);

}  // namespace

void draw_text(Image<Rgba8>& img, int x, int y, const std::string& text, Rgba8 color, int s) {
  for (std::size_t i = 0; i < text.size(); ++i) {
    const Glyph* g = glyph(text[i]);
    if (!g) continue;
    for (int r = 0; r < 7; ++r)
      for (int col = 0; col < 5; ++col)
        if (g->rows[r] & (0x10 >> col)) fill_rect(img, x + int(i) * 6 * s + col * s, y + r * s, s, s, color);
  }
}

Rgba8 ramp_color(double t) {
  static constexpr double kStops[5][3] = {{68, 1, 84}, {59, 82, 139}, {33, 145, 140}, {94, 201, 98}, {253, 231, 37}};
  t = std::clamp(t, 0.0, 1.0) * 4.0;
  const int k = std::min(3, int(t));
  const double f = t - k;
  auto ch = [&](int c) { return std::uint8_t(std::lround(kStops[k][c] + f * (kStops[k + 1][c] - kStops[k][c]))); };
  return pack_rgba(ch(0), ch(1), ch(2));
}

Image<Rgba8> heat_map(const std::vector<double>& values, int nx, int ny, double lo, double hi, const std::string& title) {
  const int cell = std::max(2, 640 / std::max(nx, ny));
  const int gx = 60, gy = 50, gw = cell * nx, gh = cell * ny;
  Image<Rgba8> img(gx + gw + 150, gy + gh + 60, kWhite);
  draw_text(img, gx, 16, title, kBlack, 2);
  for (int b = 0; b < ny; ++b)
    for (int a = 0; a < nx; ++a) {
      const double v = values[ViewId{a, b}.index(nx)];
      const Rgba8 c = std::isnan(v) ? pack_rgba(225, 225, 225) : ramp_color(hi > lo ? (v - lo) / (hi - lo) : 1.0);
      fill_rect(img, gx + a * cell, gy + b * cell, cell, cell, c);
    }
  // Axis labels: view column a (0 at the left), row b (0 at the top).
  draw_text(img, gx, gy + gh + 8, "A = 0", kBlack, 2);
  const std::string last_a = "A = " + std::to_string(nx - 1);
  draw_text(img, gx + gw - text_width(last_a, 2), gy + gh + 8, last_a, kBlack, 2);
  draw_text(img, 4, gy, "B=0", kBlack, 2);
  draw_text(img, 4, gy + gh - 14, "B=" + std::to_string(ny - 1), kBlack, 2);
  // Colour scale with five ticks.
  const int bx = gx + gw + 20, bw = 24;
  for (int y = 0; y < gh; ++y) fill_rect(img, bx, gy + y, bw, 1, ramp_color(1.0 - double(y) / std::max(1, gh - 1)));
  const int decimals = hi - lo < 0.05 ? 3 : 2;
  for (int k = 0; k <= 4; ++k) {
    const int y = gy + (gh - 1) * k / 4;
    fill_rect(img, bx + bw, y, 6, 2, kBlack);
    draw_text(img, bx + bw + 10, y - 7, fmt(hi - (hi - lo) * k / 4.0, decimals), kBlack, 2);
  }
  return img;
}

Image<Rgba8> scatter_plot(const std::vector<ChartPoint>& points, const std::string& title, const std::string& x_label,
                          const std::string& y_label) {
  static const Rgba8 kSeries[] = {pack_rgba(31, 119, 180), pack_rgba(214, 39, 40), pack_rgba(44, 160, 44),
                                  pack_rgba(148, 103, 189), pack_rgba(255, 127, 14), pack_rgba(23, 190, 207)};
  const int W = 900, H = 600, px0 = 110, py0 = 60, pw = 620, ph = 440;
  Image<Rgba8> img(W, H, kWhite);
  draw_text(img, px0, 20, title, kBlack, 2);
  if (points.empty()) return img;
  double xmin = points[0].x, xmax = xmin, ymin = points[0].y, ymax = ymin;
  for (const ChartPoint& p : points) {
    xmin = std::min(xmin, p.x); xmax = std::max(xmax, p.x); ymin = std::min(ymin, p.y); ymax = std::max(ymax, p.y);
  }
  // Log x over whole 1-2-5 steps; y padded to nice bounds.
  const double lx0 = std::floor(std::log10(std::max(xmin, 1e-9))), lx1 = std::ceil(std::log10(std::max(xmax, 1e-9)) + 1e-9);
  const double lxa = lx0, lxb = std::max(lx1, lx0 + 1);
  double yr = std::max(ymax - ymin, 0.01);
  const double ya = std::floor((ymin - 0.1 * yr) * 100) / 100, yb = std::min(1.0, std::ceil((ymax + 0.1 * yr) * 100) / 100);
  auto X = [&](double x) { return px0 + int((std::log10(x) - lxa) / (lxb - lxa) * pw); };
  auto Y = [&](double y) { return py0 + ph - int((y - ya) / std::max(1e-9, yb - ya) * ph); };
  line(img, px0, py0 + ph, px0 + pw, py0 + ph, kBlack);
  line(img, px0, py0, px0, py0 + ph, kBlack);
  for (double e = lxa; e <= lxb + 1e-9; e += 1.0)
    for (double m : {1.0, 2.0, 5.0}) {
      const double x = m * std::pow(10.0, e);
      if (std::log10(x) > lxb + 1e-9) break;
      const int sx = X(x);
      line(img, sx, py0, sx, py0 + ph, m == 1.0 ? kGrey : pack_rgba(230, 230, 230));
      const std::string t = x >= 1 ? fmt(x, 0) : fmt(x, 2);
      draw_text(img, sx - text_width(t, 2) / 2, py0 + ph + 8, t, kBlack, 2);
    }
  for (int k = 0; k <= 5; ++k) {
    const double y = ya + (yb - ya) * k / 5.0;
    const int sy = Y(y);
    line(img, px0, sy, px0 + pw, sy, pack_rgba(230, 230, 230));
    const std::string t = fmt(y, 3);
    draw_text(img, px0 - text_width(t, 2) - 8, sy - 7, t, kBlack, 2);
  }
  draw_text(img, px0 + pw / 2 - text_width(x_label, 2) / 2, py0 + ph + 34, x_label, kBlack, 2);
  draw_text(img, 8, py0 - 30, y_label, kBlack, 2);
  for (const ChartPoint& p : points) {
    const Rgba8 c = kSeries[std::size_t(p.series) % std::size(kSeries)];
    const int sx = X(p.x), sy = Y(p.y);
    fill_rect(img, sx - 5, sy - 5, 11, 11, c);
    draw_text(img, sx + 9, sy - 7, p.label, c, 2);
  }
  return img;
}

}  // namespace px
