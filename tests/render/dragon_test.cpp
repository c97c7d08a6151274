// The ground truth on a real scan made by others: the Stanford dragon (fetched by
// tools/fetch-data.sh into .cache/data; reported skipped when it is not there).
#include <algorithm>
#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>

#include "io/ply.h"
#include "render/mvr.h"
#include "scene/scene.h"
#include "support/fixtures.h"

namespace px {
namespace {

const std::string kDragon = std::string(PX_DATA_DIR) + "/dragon_vrip.ply";

TEST(Dragon, LoadsWithItsVertexCountAndBounds) {
  ASSERT_TRUE(std::filesystem::exists(kDragon)) << kDragon << " missing: run tools/fetch-data.sh";
  StatusOr<PointCloud> r = read_ply(kDragon);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const PointCloud& c = r.value();
  EXPECT_EQ(c.size(), 437645u);
  EXPECT_FALSE(c.has_file_color);
  const Bounds b = bounds(c);
  // Bounds of dragon_vrip.ply's vertices, computed with awk from the file's text.
  const double lo[3] = {-0.1083240, 0.0527295, -0.0504143}, hi[3] = {0.0965662, 0.1971730, 0.0412075};
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(c.origin[k] + b.min[k], lo[k], 1e-7) << k;
    EXPECT_NEAR(c.origin[k] + b.max[k], hi[k], 1e-7) << k;
  }
}

TEST(Dragon, GroundTruthViewsHaveNoPinHoles) {
  // Point-sampled (S = 1) 480 x 270 views, the paper's comparison size: every pixel inside
  // the silhouette must be covered. A pin-hole is an uncovered pixel whose four neighbours
  // are covered by one surface (depths within 5 mm; the fitted dragon is 0.12 m deep);
  // a gap between two surfaces at different depths is real. Splats sized from k-NN
  // spacing leave no pin-hole.
  ASSERT_TRUE(std::filesystem::exists(kDragon)) << kDragon << " missing: run tools/fetch-data.sh";
  PointCloud c = read_ply(kDragon).value();
  complete_attributes(c);
  Display d = test::small_display(480, 270, 3, 3);
  d.panel_width_m = 0.3456;
  fit_to_display(c, d, FitMode::Auto);
  const SplatPoints pts = prepare_splat_points(c, d, 1);
  for (ViewId v : {ViewId{0, 0}, ViewId{1, 1}, ViewId{2, 0}}) {
    SplatTarget t;
    t.reset(480, 270, 0);
    splat_points(pts, 0, pts.size(), d.slope_x(v.a), d.slope_y(v.b), t);
    auto cov = [&](int x, int y) { return std::isfinite(key_depth(t.key.at(x, y))); };
    int holes = 0, covered = 0;
    for (int y = 1; y < 269; ++y)
      for (int x = 1; x < 479; ++x) {
        covered += cov(x, y);
        if (cov(x, y) || !cov(x - 1, y) || !cov(x + 1, y) || !cov(x, y - 1) || !cov(x, y + 1)) continue;
        const float q[4] = {key_depth(t.key.at(x - 1, y)), key_depth(t.key.at(x + 1, y)),
                            key_depth(t.key.at(x, y - 1)), key_depth(t.key.at(x, y + 1))};
        holes += *std::max_element(q, q + 4) - *std::min_element(q, q + 4) < 0.005f;
      }
    EXPECT_GT(covered, 30000) << "view " << v.a << "," << v.b;
    EXPECT_EQ(holes, 0) << "view " << v.a << "," << v.b;
  }
}

}  // namespace
}  // namespace px
