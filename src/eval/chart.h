// Pictures of the evaluation, drawn without a plotting library: a heat map over the view
// grid with a colour scale (the paper's Fig. 15), and a labelled scatter plot (speed
// against error). Text uses a built-in 5 x 7 pixel font (digits, capitals, punctuation).
#pragma once

#include <string>
#include <vector>

#include "core/image.h"
#include "core/point_cloud.h"

namespace px {

// values: nx * ny entries, row b from the top, column a from the left; NaN = not evaluated
// (drawn grey). Colours span [lo, hi] (viridis-like; lo <= values <= hi).
Image<Rgba8> heat_map(const std::vector<double>& values, int nx, int ny, double lo, double hi, const std::string& title);

struct ChartPoint {
  double x = 0, y = 0;
  std::string label;
  int series = 0;  // colour
};
// x on a log10 axis (x > 0), y linear.
Image<Rgba8> scatter_plot(const std::vector<ChartPoint>& points, const std::string& title, const std::string& x_label,
                          const std::string& y_label);

// Draws text (upper-cased; unknown characters as blanks) at (x, y), pixel scale s.
void draw_text(Image<Rgba8>& img, int x, int y, const std::string& text, Rgba8 color, int s = 2);

// The ramp used by heat_map, t in [0, 1].
Rgba8 ramp_color(double t);

}  // namespace px
