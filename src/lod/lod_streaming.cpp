// StreamingLodBuilder (lod.h): the hash builder's table filled block by block, in two passes
// over the same blocks (out of core: source/large_scan.h), then its cells folded into levels.
#include <algorithm>
#include <memory>
#include <vector>

#include "core/status.h"
#include "lod/lod_internal.h"

namespace px {

using lod_detail::cells_of_table;
using lod_detail::CellTable;
using lod_detail::fold_levels;
using lod_detail::Grid;
using lod_detail::HashCell;
using lod_detail::make_grid;

struct StreamingLodBuilder::State {
  Grid grid;
  CellTable table;
  PointCloud level_input;  // origin 0, has_file_color: what the levels copy from their input
  LodBuilder::Scratch scratch;
};

StreamingLodBuilder::StreamingLodBuilder(const Bounds& bounds, float finest_cell, bool has_file_color)
    : s_(std::make_unique<State>()) {
  PX_ASSERT(finest_cell > 0);
  s_->grid = make_grid(bounds, finest_cell);
  s_->level_input.has_file_color = has_file_color;
}

StreamingLodBuilder::~StreamingLodBuilder() = default;

std::size_t StreamingLodBuilder::cells(int coarser) const {
  if (coarser == 0) return s_->table.used();
  std::vector<std::uint64_t> parents;
  parents.reserve(s_->table.used());
  for (const HashCell& c : s_->table.slots())
    if (c.code != CellTable::kEmpty) parents.push_back(c.code >> (3 * coarser));
  std::sort(parents.begin(), parents.end());
  return std::size_t(std::unique(parents.begin(), parents.end()) - parents.begin());
}
double StreamingLodBuilder::finest_cell() const { return s_->grid.cell(); }

namespace {

// The finest cell of each point of a block, as cells_by_hash computes them.
template <typename Fn>
void for_each_code(const PointCloud& b, const Grid& g, Fn&& fn) {
  const double inv = 1.0 / g.cell();
  const std::uint32_t max_key = std::uint32_t((std::uint64_t(1) << g.depth) - 1);
  for (std::size_t i = 0; i < b.size(); ++i)
    fn(i, lod_detail::morton(lod_detail::cell_key(b.x[i], g.min[0], inv, max_key),
                             lod_detail::cell_key(b.y[i], g.min[1], inv, max_key),
                             lod_detail::cell_key(b.z[i], g.min[2], inv, max_key)));
}

}  // namespace

void StreamingLodBuilder::add_fronts(const PointCloud& b) {
  CellTable& table = s_->table;
  std::uint64_t last = CellTable::kEmpty;
  HashCell* c = nullptr;
  for_each_code(b, s_->grid, [&](std::size_t i, std::uint64_t code) {
    if (code != last) {
      c = &table.at(code);
      last = code;
    }
    c->front = std::max(c->front, b.z[i]);
    ++c->all;
  });
  points_ += b.size();
}

void StreamingLodBuilder::add_sums(const PointCloud& b) {
  PX_ASSERT(b.color.size() == b.size());
  const float slab = float(kLodFrontSlab * s_->grid.cell());
  CellTable& table = s_->table;
  std::uint64_t last = CellTable::kEmpty;
  HashCell* c = nullptr;
  float cut = 0;
  const Grid& g = s_->grid;
  float corner[3] = {0, 0, 0};
  for_each_code(b, g, [&](std::size_t i, std::uint64_t code) {
    if (code != last) {
      c = &table.find_mutable(code);  // every point was in the first pass
      cut = c->front - slab;
      last = code;
      const auto k = lod_detail::unmorton(code);
      for (int a = 0; a < 3; ++a) corner[a] = float(g.min[a] + double(k[std::size_t(a)]) * g.cell());
    }
    if (b.z[i] < cut) return;
    c->x += b.x[i] - corner[0];
    c->y += b.y[i] - corner[1];
    c->z += b.z[i] - corner[2];
    c->r += red(b.color[i]);
    c->g += green(b.color[i]);
    c->b += blue(b.color[i]);
    ++c->n;
  });
}

Lod StreamingLodBuilder::finish() {
  Lod lod;
  lod.depth = s_->grid.depth;
  lod.method = LodMethod::Hash;
  cells_of_table(s_->table, s_->grid, lod, s_->scratch, true);
  std::vector<LodLevel> old;
  fold_levels(s_->grid, s_->level_input, 0, false, old, lod, s_->scratch);
  return lod;
}

}  // namespace px
