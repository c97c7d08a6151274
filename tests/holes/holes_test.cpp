// Hole filling's rules one by one (src/holes/holes.h, holes.cpp), on small hand-made images:
// the previous frame's depth, the neighbour mean where that was a hole too, background, the
// first-frame farthest-surface rule (row and column), and this frame's references before the
// previous frame's.
#include "holes/holes.h"

#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

namespace px {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
const Rgba8 kBackground = pack_rgba(1, 2, 3);
const Rgba8 kNear = pack_rgba(200, 0, 0), kFar = pack_rgba(0, 200, 0), kSeen = pack_rgba(0, 0, 200),
            kOther = pack_rgba(90, 90, 0), kUnset = pack_rgba(7, 7, 7);

// A target view of W x H subpixels, column-major (line = column x), every sample on a
// surface at q = 1 except the holes (+inf) the test makes.
struct Target {
  LineImage img;
  Target(int w, int h) { img.resize(w, h); for (float& q : img.q) q = 1.0f; for (Rgba8& c : img.color) c = kUnset; }
  std::size_t at(int x, int y) const { return std::size_t(x) * std::size_t(img.length) + std::size_t(y); }
  void set(int x, int y, float q, Rgba8 c = kUnset) { img.q[at(x, y)] = q; img.color[at(x, y)] = c; }
  void hole(int x, int y) { set(x, y, kInf); }
  float q(int x, int y) const { return img.q[at(x, y)]; }
  Rgba8 c(int x, int y) const { return img.color[at(x, y)]; }
};

// A reference view of W x H, row-major, at slopes (sx, sy), seeing nothing the tests ask for
// (q = 50) except where set.
ReferenceView reference(int w, int h, double sx, double sy) {
  ReferenceView r;
  r.image.resize(h, w);
  for (float& q : r.image.q) q = 50.0f;
  for (Rgba8& c : r.image.color) c = kOther;
  r.sx = sx;
  r.sy = sy;
  return r;
}
void see(ReferenceView& r, int x, int y, float q, Rgba8 c) {
  r.image.q[std::size_t(y) * std::size_t(r.image.length) + std::size_t(x)] = q;
  r.image.color[std::size_t(y) * std::size_t(r.image.length) + std::size_t(x)] = c;
}

// kx = ky = 5 subpixels per metre: a view 0.1 away in slope sees depth q = 2 one subpixel
// over (0.1 * 2 * 5 = 1).
HoleFillContext context(const std::vector<ReferenceView>& refs, const std::vector<ReferenceView>& prev_refs = {}) {
  HoleFillContext ctx;
  ctx.refs = refs;
  ctx.prev_refs = prev_refs;
  ctx.kx = ctx.ky = 5.0f;
  ctx.depth_tol = 0.1f;
  ctx.q_background = 10.0f;
  ctx.background = kBackground;
  return ctx;
}

HoleStats fill(Target& t, double sx, double sy, const std::vector<float>& prev, const HoleFillContext& ctx,
               HoleScratch& scratch) {
  return fill_holes(t.img, sx, sy, 1, prev, t.img.lines, t.img.length, ctx, scratch);
}

TEST(Holes, NoHoleChangesNothing) {
  Target t(4, 3);
  const std::vector<ReferenceView> refs{reference(4, 3, 0, 0)};
  HoleScratch s;
  const HoleStats st = fill(t, 0, 0, {}, context(refs), s);
  EXPECT_EQ(st.holes, 0u);
  for (float q : t.img.q) EXPECT_EQ(q, 1.0f);
}

TEST(Holes, PreviousFrameDepthBackwardWarpedIntoTheReference) {
  // The hole at (2, 1); the previous frame had depth 2 there. The view sits at sx = 0.1, the
  // reference at 0: depth 2 is one subpixel to the left in the reference, (1, 1), which sees
  // q = 2; the reference's own (2, 1) also has q = 2 but another colour (the wrong pixel).
  Target t(5, 3);
  t.hole(2, 1);
  std::vector<float> prev(5 * 3, 1.0f);
  prev[1 * 5 + 2] = 2.0f;
  std::vector<ReferenceView> refs{reference(5, 3, 0, 0)};
  see(refs[0], 1, 1, 2.0f, kSeen);
  see(refs[0], 2, 1, 2.0f, kOther);
  HoleScratch s;
  const HoleStats st = fill(t, 0.1, 0, prev, context(refs), s);
  EXPECT_EQ(st.holes, 1u);
  EXPECT_EQ(st.from_previous, 1u);
  EXPECT_EQ(t.q(2, 1), 2.0f);
  EXPECT_EQ(t.c(2, 1), kSeen);
  ASSERT_EQ(s.mask.size(), t.img.q.size());
  for (int x = 0; x < 5; ++x)
    for (int y = 0; y < 3; ++y) EXPECT_EQ(s.mask[t.at(x, y)], (x == 2 && y == 1) ? 1 : 0) << x << "," << y;
  // In y the sign flips (rows grow downwards while s_y falls): at sy = 0.1 depth 2 is one
  // row down in the reference.
  Target u(5, 3);
  u.hole(2, 1);
  std::vector<ReferenceView> refs_y{reference(5, 3, 0, 0)};
  see(refs_y[0], 2, 2, 2.0f, kSeen);
  HoleScratch s2;
  EXPECT_EQ(fill(u, 0, 0.1, prev, context(refs_y), s2).from_previous, 1u);
  EXPECT_EQ(u.c(2, 1), kSeen);
}

TEST(Holes, WhereThePreviousFrameWasAHoleTooItsNeighboursMeanDepth) {
  // Previous frame: NaN (a hole) at (2, 1); neighbours 1.5 and 2.5 (left, right), +inf (no
  // surface, not counted) elsewhere: their mean is 2, which the reference sees at (1, 1).
  Target t(5, 3);
  t.hole(2, 1);
  std::vector<float> prev(5 * 3, kInf);
  prev[1 * 5 + 2] = kNaN;
  prev[1 * 5 + 1] = 1.5f;
  prev[1 * 5 + 3] = 2.5f;
  std::vector<ReferenceView> refs{reference(5, 3, 0, 0)};
  see(refs[0], 1, 1, 2.0f, kSeen);
  HoleScratch s;
  const HoleStats st = fill(t, 0.1, 0, prev, context(refs), s);
  EXPECT_EQ(st.from_previous, 1u);
  EXPECT_EQ(t.q(2, 1), 2.0f);
  EXPECT_EQ(t.c(2, 1), kSeen);
}

TEST(Holes, NoSurfaceThereInThePreviousFrameIsBackground) {
  // Previous frame +inf at the hole: background, though the row's bounds are surfaces the
  // reference sees.
  Target t(5, 3);
  t.hole(2, 1);
  std::vector<float> prev(5 * 3, 1.0f);
  prev[1 * 5 + 2] = kInf;
  std::vector<ReferenceView> refs{reference(5, 3, 0, 0)};
  for (int x = 0; x < 5; ++x) see(refs[0], x, 1, 1.0f, kSeen);
  HoleScratch s;
  const HoleStats st = fill(t, 0, 0, prev, context(refs), s);
  EXPECT_EQ(st.background, 1u);
  EXPECT_EQ(t.q(2, 1), 10.0f);  // the background plane's q
  EXPECT_EQ(t.c(2, 1), kBackground);
}

TEST(Holes, FirstFrameTakesTheFarthestBoundingSurfaceOfTheRow) {
  // One row: near (q 1) | hole | far (q 3). A disocclusion belongs to the far surface: its
  // depth, and the colour a reference sees at that depth (view at sx 0.1, reference at 0:
  // q 3 is 1.5 subpixels left, reference pixel 0).
  Target t(3, 1);
  t.set(0, 0, 1.0f, kNear);
  t.hole(1, 0);
  t.set(2, 0, 3.0f, kFar);
  std::vector<ReferenceView> refs{reference(3, 1, 0, 0)};
  see(refs[0], 0, 0, 3.2f, kSeen);  // within the looser tolerance, 4 x 0.1, of the guess
  HoleScratch s;
  const HoleStats st = fill(t, 0.1, 0, {}, context(refs), s);
  EXPECT_EQ(st.from_side, 1u);
  EXPECT_EQ(t.q(1, 0), 3.0f);
  EXPECT_EQ(t.c(1, 0), kSeen);
}

TEST(Holes, FirstFrameFarthestOfRowAndColumn) {
  // A 3 x 3 view, the centre a hole: left/right q 1, above/below q 5 (farther): the column's
  // surface wins; no reference sees it (the reference's pixel on the ray holds something
  // nearer, q 0.5) and the gap lies inside that one surface (5 and 5), so its colour is copied.
  Target t(3, 3);
  t.set(0, 1, 1.0f, kNear);
  t.set(2, 1, 1.0f, kNear);
  t.set(1, 0, 5.0f, kFar);
  t.set(1, 2, 5.0f, kFar);
  t.hole(1, 1);
  std::vector<ReferenceView> refs{reference(3, 3, 0, 0)};
  see(refs[0], 1, 1, 0.5f, kOther);
  HoleScratch s;
  const HoleStats st = fill(t, 0, 0, {}, context(refs), s);
  EXPECT_EQ(st.copied, 1u);
  EXPECT_EQ(t.q(1, 1), 5.0f);
  EXPECT_EQ(t.c(1, 1), kFar);
}

TEST(Holes, FirstFrameGapBetweenTwoSurfacesNoReferenceSeesIsBackground) {
  // Row: q 1 | hole | q 3, no reference sees q 3 there, and the bounds are two surfaces
  // (|1 - 3| > 4 x 0.1): background, not a copy.
  Target t(3, 1);
  t.set(0, 0, 1.0f, kNear);
  t.hole(1, 0);
  t.set(2, 0, 3.0f, kFar);
  const std::vector<ReferenceView> refs{reference(3, 1, 0, 0)};
  HoleScratch s;
  const HoleStats st = fill(t, 0, 0, {}, context(refs), s);
  EXPECT_EQ(st.background, 1u);
  EXPECT_EQ(t.q(1, 0), 10.0f);
  EXPECT_EQ(t.c(1, 0), kBackground);
  // The same gap inside one surface (q 3 and 3.2, within 4 x 0.1), where the reference's
  // pixel on the ray holds something nearer (q 0.5: it cannot see the surface there) is a
  // crack: copied from the farther bound.
  Target u(3, 1);
  u.set(0, 0, 3.2f, kNear);
  u.hole(1, 0);
  u.set(2, 0, 3.0f, kFar);
  std::vector<ReferenceView> occluded{reference(3, 1, 0, 0)};
  see(occluded[0], 1, 0, 0.5f, kOther);
  HoleScratch s2;
  EXPECT_EQ(fill(u, 0, 0, {}, context(occluded), s2).copied, 1u);
  EXPECT_EQ(u.q(1, 0), 3.2f);
  EXPECT_EQ(u.c(1, 0), kNear);
}

TEST(Holes, FirstFrameGapInsideOneSurfaceThatAReferenceSeesPastShowsWhatLiesBehind) {
  // Bounds q 3.2 and 3 (one surface), and no reference sees q 3.2 on the ray: but the
  // reference's pixel there holds q 6, farther than the surface: a surface at 3.2 would
  // have hidden it, so the gap lies between two parts of the surface (a dragon's coils) and
  // shows what is behind: q 6 and the colour a reference sees at that depth (view at sx 0.1:
  // q 6 is 3 subpixels left of q 0, q 3.2 1.6; the reference is 6 wide, the hole at x 4).
  Target t(6, 1);
  t.set(3, 0, 3.2f, kNear);
  t.hole(4, 0);
  t.set(5, 0, 3.0f, kFar);
  std::vector<ReferenceView> refs{reference(6, 1, 0, 0)};
  see(refs[0], 2, 0, 6.0f, kOther);  // what the ray at q 3.2 meets: farther
  see(refs[0], 1, 0, 6.0f, kSeen);   // the ray at q 6: the surface behind, seen
  HoleScratch s;
  HoleStats st = fill(t, 0.1, 0, {}, context(refs), s);
  EXPECT_EQ(st.copied, 0u);
  EXPECT_EQ(st.from_side, 1u);
  EXPECT_EQ(t.q(4, 0), 6.0f);
  EXPECT_EQ(t.c(4, 0), kSeen);
  // Seen past to the background (q 10 or beyond, the reference's q 50): background.
  Target u(6, 1);
  u.set(3, 0, 3.2f, kNear);
  u.hole(4, 0);
  u.set(5, 0, 3.0f, kFar);
  const std::vector<ReferenceView> empty{reference(6, 1, 0, 0)};
  HoleScratch s2;
  st = fill(u, 0.1, 0, {}, context(empty), s2);
  EXPECT_EQ(st.copied, 0u);
  EXPECT_EQ(st.background, 1u);
  EXPECT_EQ(u.c(4, 0), kBackground);
}

TEST(Holes, FirstFrameBackgroundBoundsAndImageEdgesGiveBackground) {
  // Bounded by the background plane (q 10) on one side and a nearer surface on the other:
  // the farthest is the background. A view that is all hole has only image edges: background.
  Target t(3, 1);
  t.set(0, 0, 1.0f, kNear);
  t.hole(1, 0);
  t.set(2, 0, 10.0f, kBackground);
  const std::vector<ReferenceView> refs{reference(3, 1, 0, 0)};
  HoleScratch s;
  EXPECT_EQ(fill(t, 0, 0, {}, context(refs), s).background, 1u);
  EXPECT_EQ(t.q(1, 0), 10.0f);
  EXPECT_EQ(t.c(1, 0), kBackground);
  Target all(2, 2);
  for (int x = 0; x < 2; ++x)
    for (int y = 0; y < 2; ++y) all.hole(x, y);
  HoleScratch s2;
  const HoleStats st = fill(all, 0, 0, {}, context(refs), s2);
  EXPECT_EQ(st.holes, 4u);
  EXPECT_EQ(st.background, 4u);
  for (float q : all.img.q) EXPECT_EQ(q, 10.0f);
}

TEST(Holes, PreviousDepthNoReferenceSeesFallsBackToTheFarthestSurface) {
  // Previous depth 2, but neither this frame's nor the previous frame's references see it:
  // the first-frame rule decides (row: q 1 | hole | q 3, the reference sees q 3 in place).
  Target t(3, 1);
  t.set(0, 0, 1.0f, kNear);
  t.hole(1, 0);
  t.set(2, 0, 3.0f, kFar);
  const std::vector<float> prev{1.0f, 2.0f, 3.0f};
  std::vector<ReferenceView> refs{reference(3, 1, 0, 0)};
  see(refs[0], 1, 0, 3.0f, kSeen);
  const std::vector<ReferenceView> prev_refs{reference(3, 1, 0, 0)};
  HoleScratch s;
  const HoleStats st = fill(t, 0, 0, prev, context(refs, prev_refs), s);
  EXPECT_EQ(st.from_previous, 0u);
  EXPECT_EQ(st.from_side, 1u);
  EXPECT_EQ(t.q(1, 0), 3.0f);
  EXPECT_EQ(t.c(1, 0), kSeen);
}

TEST(Holes, ThisFramesReferencesBeforeThePreviousFramesAndNearestFirst) {
  // Previous depth 2 at the hole (view at slope 0). The previous frame's reference sees it;
  // this frame's do not: the previous reference's colour. Then this frame's far reference sees
  // it too: it wins over the previous frame's. Then a nearer reference of this frame sees it
  // as well: the nearest wins.
  const std::vector<float> prev{1.0f, 2.0f, 1.0f};
  auto run = [&](const std::vector<ReferenceView>& refs, const std::vector<ReferenceView>& prev_refs, HoleStats& st) {
    Target t(3, 1);
    t.hole(1, 0);
    HoleScratch s;
    st = fill(t, 0, 0, prev, context(refs, prev_refs), s);
    EXPECT_EQ(t.q(1, 0), 2.0f);
    return t.c(1, 0);
  };
  // Two references at slopes (0, 0.02) (farther) and (0, 0.01) (nearer): depth 2 lands 0.2
  // and 0.1 rows up from the pixel centre (y 0.5), still row 0, pixel 1 in both.
  std::vector<ReferenceView> prev_refs{reference(3, 1, 0, 0.02), reference(3, 1, 0, 0.01)};
  see(prev_refs[0], 1, 0, 2.0f, kOther);
  see(prev_refs[1], 1, 0, 2.0f, kOther);
  std::vector<ReferenceView> refs{reference(3, 1, 0, 0.02), reference(3, 1, 0, 0.01)};
  HoleStats st;
  EXPECT_EQ(run(refs, prev_refs, st), kOther);
  EXPECT_EQ(st.from_previous, 1u);
  see(refs[0], 1, 0, 2.0f, kFar);  // this frame, the farther reference
  EXPECT_EQ(run(refs, prev_refs, st), kFar);
  see(refs[1], 1, 0, 2.0f, kNear);  // this frame, the nearer reference
  EXPECT_EQ(run(refs, prev_refs, st), kNear);
  EXPECT_EQ(st.from_previous, 1u);
}

}  // namespace
}  // namespace px
