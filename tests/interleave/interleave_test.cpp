#include "interleave/interleave.h"

#include <gtest/gtest.h>

#include "support/fixtures.h"

namespace px {
namespace {

// View (a, b) pixel (l, m) holds the code a*1000 + b*100 + l*10 + m.
ViewSet coded_views(const Display& d) {
  ViewSet v(d);
  for (int b = 0; b < d.views_y(); ++b)
    for (int a = 0; a < d.views_x(); ++a)
      for (int m = 0; m < d.lenses_y(); ++m)
        for (int l = 0; l < d.lenses_x(); ++l) v.view({a, b})[std::size_t(m) * d.lenses_x() + l] = Rgba8(a * 1000 + b * 100 + l * 10 + m);
  return v;
}

TEST(Interleave, TwoByTwoLensesOfThreeByThreeViewsByHand) {
  // 2 x 2 lenses, 3 x 3 pixels each (3 x 3 views): EIA 6 x 6. Under lens (l, m) the pixel at
  // offset (k, n) shows view (2 - k, 2 - n) at pixel (l, m): each lens image is inverted.
  const Display d = test::small_display(2, 2, 3, 3);
  const Image<Rgba8> eia = interleave(d, coded_views(d), 9999);
  const unsigned expected[6][6] = {
      // i = 0     1     2     3     4     5
      {2200, 1200, 200, 2210, 1210, 210},  // j = 0: lens row m = 0, view row b = 2
      {2100, 1100, 100, 2110, 1110, 110},  // j = 1: m = 0, b = 1
      {2000, 1000, 0, 2010, 1010, 10},     // j = 2: m = 0, b = 0
      {2201, 1201, 201, 2211, 1211, 211},  // j = 3: m = 1, b = 2
      {2101, 1101, 101, 2111, 1111, 111},  // j = 4: m = 1, b = 1
      {2001, 1001, 1, 2011, 1011, 11},     // j = 5: m = 1, b = 0
  };
  ASSERT_EQ(eia.width, 6);
  ASSERT_EQ(eia.height, 6);
  for (int j = 0; j < 6; ++j)
    for (int i = 0; i < 6; ++i) EXPECT_EQ(eia.at(i, j), expected[j][i]) << "EIA pixel (" << i << ", " << j << ")";
}

TEST(Interleave, PartialLensesAtTheEdgeStayBackground) {
  Display d = test::small_display(2, 2, 3, 3);
  d.panel_px_x = 7;  // one column and two rows beyond the last whole lens
  d.panel_px_y = 8;
  const Image<Rgba8> eia = interleave(d, coded_views(d), 9999);
  for (int j = 0; j < 8; ++j) EXPECT_EQ(eia.at(6, j), 9999u);
  for (int i = 0; i < 7; ++i) { EXPECT_EQ(eia.at(i, 6), 9999u); EXPECT_EQ(eia.at(i, 7), 9999u); }
  EXPECT_EQ(eia.at(0, 0), 2200u);
}

TEST(Interleave, ExtractInvertsInterleaveForEveryView) {
  Display d = test::small_display(5, 4, 7, 3);  // lens pitch differs in x and y
  d.panel_px_x += 2;
  const ViewSet views = coded_views(d);
  const Image<Rgba8> eia = interleave(d, views, 9999);
  std::vector<Rgba8> back(views.view_pixels());
  for (int b = 0; b < d.views_y(); ++b)
    for (int a = 0; a < d.views_x(); ++a) {
      extract_view(d, eia, {a, b}, back);
      const auto want = views.view({a, b});
      ASSERT_TRUE(std::equal(back.begin(), back.end(), want.begin())) << "view " << a << "," << b;
    }
}

}  // namespace
}  // namespace px
