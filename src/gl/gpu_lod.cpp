// The per-frame level of detail on the GPU (gpu_lod.h): the dispatches of shaders/lod_*.comp,
// one depth after another, and the chunk tables read back into the level of detail's shape.
#include "gl/gpu_lod.h"

#include <algorithm>
#include <bit>
#include <cstring>
#include <limits>
#include <span>
#include <string>

#include "display/display.h"
#include "lod/lod_internal.h"

namespace px {
namespace {

constexpr std::size_t kChunks = std::size_t(1) << (3 * kChunkDepth);
constexpr std::size_t kSortBlock = 4096;  // lod_sort.comp's codes a workgroup
constexpr std::size_t kScanBlock = 1024;  // lod_scan.comp's words a workgroup
constexpr std::size_t kCellBytes = 64;    // lod_cells.comp's Cell
constexpr std::size_t kMostPoints = std::size_t(1) << 24;
// The most words lod_scan.comp WHOLE scans (a sort pass's histogram: 16 words a block).
constexpr std::size_t kWholeScan = 16 * (kMostPoints / kSortBlock);
// The plan's words (lod_scan.comp PLAN's k*): per count c (0: the points, 1 + l: depth index
// l's cells) the count, its dispatch sizes (6 words from kPlanArgs + 6 c; a depth's only),
// its level kept, first point and table word; then the levels kept, the points written, the
// last kept level's cells and whether the output was too small.
constexpr std::size_t kPlanArgs = 32, kPlanKeep = 224, kPlanFirst = 256, kPlanTotal = 321, kPlanGrown = 323, kPlanWords = 324;
// The grid made on the GPU (lod_keys.comp GRID's GridValues, kGridWords words): its first
// kGridHead words (the depth, a pad, min x y z, the side and the finest cell asked for as
// doubles' words, low first), copied after
// the plan's words and read with them; then, where the chunks' bounds stay on the GPU, the
// depth range under the last pose asked for (warp_plan.comp's q_min, q_max: depth_range).
constexpr std::size_t kGridWords = 2 + 2 * 3 + 2 + 2 + 2 + 2 * 22 + 22, kGridHead = 12;
constexpr std::size_t kPlanGrid = kPlanWords, kPlanRange = kPlanGrid + kGridHead, kPlanRead = kPlanRange + 2;
static_assert(kMaxDepth == 21, "lod_keys.comp's GridValues holds 22 depths");

double double_at(const std::uint32_t* w) {  // a double from its two words (low first)
  return std::bit_cast<double>(std::uint64_t(w[0]) | std::uint64_t(w[1]) << 32);
}

float from_ordered(std::uint32_t u) {  // lod_cells.comp ordered()'s inverse
  return std::bit_cast<float>((u & 0x80000000u) ? u & 0x7fffffffu : ~u);
}

}  // namespace

GpuLodBuilder::~GpuLodBuilder() = default;

StatusOr<std::unique_ptr<GpuLodBuilder>> GpuLodBuilder::make() {
  std::unique_ptr<GpuLodBuilder> b(new GpuLodBuilder);
  PX_ASSIGN_OR_RETURN(b->bounds_, compile_builtin("lod_keys.comp", {"BOUNDS"}));
  PX_ASSIGN_OR_RETURN(b->grid_, compile_builtin("lod_keys.comp", {"GRID"}));
  // The CPU's constants, once (a program keeps its uniforms).
  b->grid_.set("u_margin", lod_detail::kGridMargin);
  b->grid_.set("u_floor", lod_detail::kGridFloor);
  b->grid_.set("u_radius_per_cell", kLodRadiusPerCell);
  b->grid_.set("u_front_slab", kLodFrontSlab);
  b->grid_.set("u_least_depth", kChunkDepth);
  b->grid_.set("u_most_depth", kMaxDepth);
  PX_ASSIGN_OR_RETURN(b->keys_, compile_builtin("lod_keys.comp"));
  PX_ASSIGN_OR_RETURN(b->sort_count_, compile_builtin("lod_sort.comp", {"COUNT"}));
  PX_ASSIGN_OR_RETURN(b->sort_scatter_, compile_builtin("lod_sort.comp", {"SCATTER"}));
  PX_ASSIGN_OR_RETURN(b->scan_whole_, compile_builtin("lod_scan.comp", {"WHOLE"}));
  PX_ASSIGN_OR_RETURN(b->counted_reduce_, compile_builtin("lod_scan.comp", {"REDUCE", "COUNTED"}));
  PX_ASSIGN_OR_RETURN(b->counted_top_, compile_builtin("lod_scan.comp", {"TOP", "COUNTED", "PLAN"}));
  PX_ASSIGN_OR_RETURN(b->counted_starts_, compile_builtin("lod_scan.comp", {"SPREAD", "STARTS", "COUNTED"}));
  PX_ASSIGN_OR_RETURN(b->point_heads_, compile_builtin("lod_cells.comp", {"POINT_HEADS"}));
  PX_ASSIGN_OR_RETURN(b->finest_, compile_builtin("lod_cells.comp", {"FINEST"}));
  PX_ASSIGN_OR_RETURN(b->merge_, compile_builtin("lod_cells.comp", {"MERGE"}));
  PX_ASSIGN_OR_RETURN(b->level_, compile_builtin("lod_cells.comp", {"LEVEL"}));
  PX_ASSIGN_OR_RETURN(b->level_heads_, compile_builtin("lod_cells.comp", {"LEVEL", "HEADS"}));
  PX_ASSIGN_OR_RETURN(b->range_plan_, compile_builtin("warp_plan.comp"));
  b->meta_.reserve(16);
  return b;
}

Status GpuLodBuilder::supports(const PointCloud& cloud) const {
  const std::size_t n = cloud.size();
  if (n == 0) return Status::error("GPU level of detail: no points");
  if (cloud.color.size() != n) return Status::error("GPU level of detail: the points have no colour");
  if (cloud.radius.size() != n)
    return Status::error("GPU level of detail: the points have no radii (their spacing floors are built on the host)");
  if (cloud.categorical_color)
    return Status::error("GPU level of detail: a palette of classes (the cells' colour vote is built on the host)");
  if (n > kMostPoints)
    return Status::error("GPU level of detail: " + std::to_string(n) + " points, more than the " + std::to_string(kMostPoints) +
                         " a chunk's 32-bit colour sums allow");
  const std::size_t block = std::size_t(std::max<std::int64_t>(max_storage_block(), 1 << 20));
  if (n * kCellBytes > block)
    return Status::error("GPU level of detail: " + std::to_string(n) + " points' cells (64 bytes each) exceed the driver's largest storage block (" +
                         std::to_string(block >> 20) + " MiB)");
  return ok_status();
}

void GpuLodBuilder::scan(const GlBuffer& in, std::size_t count, GlBuffer& out) {
  PX_ASSERT(count <= kWholeScan);  // (supports(): at most kMostPoints points)
  bind_in_order({&in, &sums_, &out, &meta_});
  scan_whole_.use();
  scan_whole_.set("u_count", unsigned(count));
  scan_whole_.set("u_total_at", 0u);
  dispatch(1, 1, 1);
}

Status GpuLodBuilder::build(const PointCloud& cloud, const LodBuildOptions& options) {
  PX_RETURN_IF_ERROR(supports(cloud));
  // The points (the grid from their bounds is reduced on the GPU: build_once).
  // Written once by the host, into the upload ring's mapping, then copied on the GPU into the input.
  input(cloud.size());
  ring_.begin(GlUploadRing::need(cloud.size() * 20, 5));
  ring_.put(cloud.x, in_[0]);
  ring_.put(cloud.y, in_[1]);
  ring_.put(cloud.z, in_[2]);
  ring_.put(cloud.radius, in_[3]);
  ring_.put(cloud.color, in_[4]);
  ring_.end();
  input_tag_ = 0;
  uploaded_bytes_ += cloud.size() * 20;
  return build_from_input(cloud, options, nullptr);
}

std::array<GlBuffer, 5>& GpuLodBuilder::input(std::size_t n) {
  for (auto& b : in_)
    if (b.reserve(n * 4)) input_tag_ = 0;  // (made anew: nothing of the last filler's is left)
  return in_;
}

Status GpuLodBuilder::build_from_input(const PointCloud& like, const LodBuildOptions& options, const FinestCellRule* finest) {
  PX_RETURN_IF_ERROR(supports(like));
  // Once more where the depth assumed was not the grid's (the next assumes the grid's) or the
  // levels outgrew the output (now large enough): three builds at most, a depth missed and
  // then the output outgrown (the grid is the same from build to build of the same points).
  for (int built = 0;; ++built) {
    PX_ASSERT(built < 3);
    bool again = false;
    PX_RETURN_IF_ERROR(build_once(like, options, finest, again));
    if (!again) break;
  }
  return ok_status();
}

Status GpuLodBuilder::build_once(const PointCloud& cloud, const LodBuildOptions& options, const FinestCellRule* finest,
                                 bool& again) {
  const std::size_t n = cloud.size();
  range_fresh_ = false;  // (the chunks change)
  ++builds_;
  // The grid, made on the GPU from the points' bounds reduced there (make_grid's values, and
  // what the shaders derive from them, in grid_: lod_keys.comp GRID). Its finest cell: the
  // one options gives, else the display's rule at the points' largest z (finest), else twice
  // the median radius (the host's, as make_grid's).
  const std::uint32_t empty[6] = {~0u, ~0u, ~0u, 0u, 0u, 0u};
  box_.reserve(sizeof empty);
  box_.write(empty, sizeof empty);
  bind_in_order({&in_[0], &in_[1], &in_[2], &box_});
  bounds_.use();
  bounds_.set("u_count", unsigned(n));
  dispatch(std::min(groups(n, 256 * 16), 256u), 1, 1);
  double cell = options.finest_cell;
  if (!(cell > 0) && !finest) {
    median_.assign(cloud.radius.begin(), cloud.radius.end());
    std::nth_element(median_.begin(), median_.begin() + std::ptrdiff_t(median_.size() / 2), median_.end());
    cell = 2.0 * median_[median_.size() / 2];
  }
  const bool rule = !(options.finest_cell > 0) && finest;
  const FinestCellRule none;
  const FinestCellRule& r = rule ? *finest : none;
  grid_buf_.reserve(kGridWords * 4);
  grid_buf_.bind(12);  // (the grid's binding in every shader of the build: nothing else binds 12)
  grid_.use();
  grid_.set("u_cell", rule ? 0.0 : cell);
  grid_.set("u_rule", rule ? 1 : 0);
  grid_.set("u_tolerance_px", r.tolerance_px);
  grid_.set("u_view_px_per_m", r.view_px_per_m);
  grid_.set("u_distance_m", r.distance_m);
  grid_.set("u_nearest_m", r.nearest_m);
  grid_.set("u_infinite", r.infinite ? 1 : 0);
  dispatch(1, 1, 1, Visible::ToCopies);  // (its head is copied into the plan)
  // The depth the dispatches below assume (the sort's passes, the loop over depths): the last
  // build's, not waited for; the grid's own comes back with the plan, and where it differs
  // the build is made again (again). The first build reads the grid's now.
  if (last_depth_ == 0) {
    std::uint32_t head[kGridHead];
    grid_buf_.read(head, sizeof head);
    last_depth_ = int(head[0]);
  }
  const int depth_b = last_depth_;
  const int low = depth_b - kChunkDepth;
  const std::size_t depths = std::size_t(low) + 1;

  // The points' codes in identity order.
  for (auto& b : key_) b.reserve(n * 8);
  for (auto& b : index_) b.reserve(n * 4);
  bind_in_order({&in_[0], &in_[1], &in_[2], &key_[0], &index_[0]});
  keys_.use();
  keys_.set("u_count", unsigned(n));
  keys_.set("u_depth", depth_b);
  dispatch(groups(n, 256), 1, 1);

  // The stable radix sort, 4 bits a pass over the code's 3 B bits.
  const std::size_t blocks = (n + kSortBlock - 1) / kSortBlock;
  hist_.reserve(16 * blocks * 4);
  hist_at_.reserve(16 * blocks * 4);
  int cur = 0;
  for (int shift = 0; shift < 3 * depth_b; shift += 4) {
    bind_in_order({&key_[cur], &index_[cur], &hist_});
    sort_count_.use();
    sort_count_.set("u_count", unsigned(n));
    sort_count_.set("u_blocks", unsigned(blocks));
    sort_count_.set("u_shift", shift);
    dispatch(unsigned(blocks), 1, 1);
    scan(hist_, 16 * blocks, hist_at_);
    bind_in_order({&key_[cur], &index_[cur], &hist_at_, &key_[1 - cur], &index_[1 - cur]});
    sort_scatter_.use();
    sort_scatter_.set("u_count", unsigned(n));
    sort_scatter_.set("u_blocks", unsigned(blocks));
    sort_scatter_.set("u_shift", shift);
    dispatch(unsigned(blocks), 1, 1);
    cur = 1 - cur;
  }

  // The finest cells, from the runs of equal codes, then each coarser depth's to the chunk
  // depth, every count where the scans leave it on the GPU (the plan, lod_scan.comp PLAN:
  // count c of the points (0) or depth index c - 1's cells, and each dispatch over a depth's
  // cells sized from it, indirectly), read back once at the end with which levels it kept.
  // A depth's points are written where levels_by_chunks keeps its level: the last (the chunk
  // depth), the first, and those that merge at least a tenth of the points of the finer one
  // kept (so the kept levels shrink by a tenth at least, and hold at most 10 n points, plus a
  // cell a chunk).
  if (out_points_ < 2 * n) {
    out_points_ = 2 * n;
    for (auto& b : out_) b.reserve(out_points_ * 4);
  }
  plan_.reserve(kPlanRead * 4);
  plan_.fill(0u, kPlanWords * 4);       // (cleared on the GPU: nothing uploaded)
  plan_.fill(std::uint32_t(n), 4);      // count 0: the points
  const auto groups_of = [](std::size_t c) { return (kPlanArgs + 6 * c) * 4; };     // 256 items a workgroup
  const auto blocks_of = [](std::size_t c) { return (kPlanArgs + 6 * c + 3) * 4; };  // kScanBlock words a workgroup
  // A dispatch over count c's blocks: the points' (c = 0) sized here, from their count the host
  // knows, each depth's from its plan.
  const auto over_blocks = [&](std::size_t c) {
    if (c == 0)
      dispatch(groups(n, kScanBlock), 1, 1);
    else
      dispatch_indirect(plan_, blocks_of(c));
  };
  // Runs of flags over count c: each run's first into start_, their number into count c + 1,
  // and then (in the scan's one-workgroup dispatch) count c + 1's plan, a depth's (last: the
  // chunk depth's).
  const auto runs = [&](std::size_t c, bool last) {
    bind_in_order({&flag_, &sums_, &start_, &plan_});
    counted_reduce_.use();
    counted_reduce_.set("u_count_at", unsigned(c));
    over_blocks(c);
    counted_top_.use();
    counted_top_.set("u_count_at", unsigned(c));
    counted_top_.set("u_total_at", unsigned(c + 1));
    counted_top_.set("u_last", last ? 1u : 0u);
    counted_top_.set("u_capacity", unsigned(out_points_));
    dispatch(1, 1, 1, Visible::ToCommands);
    counted_starts_.use();
    counted_starts_.set("u_count_at", unsigned(c));
    over_blocks(c);
  };
  flag_.reserve(n * 4);
  start_.reserve((n + 1) * 4);
  sums_.reserve((n + kScanBlock - 1) / kScanBlock * 4);
  for (auto& b : cells_) b.reserve(n * kCellBytes);  // (at most a cell a point; supports() checked it fits)
  bind_in_order({&key_[cur], &flag_});
  point_heads_.use();
  point_heads_.set("u_count", unsigned(n));
  dispatch(groups(n, 256), 1, 1);
  runs(0, depth_b == kChunkDepth);
  bmin_.reserve(3 * kChunks * 4);
  bmax_.reserve(3 * kChunks * 4);
  bmin_.fill(~0u, 3 * kChunks * 4);
  bmax_.fill(0u, 3 * kChunks * 4);
  chunk_first_.reserve(depths * kChunks * 4);
  chunk_radius_.reserve(depths * kChunks * 4);
  chunk_radius_.fill(0u, depths * kChunks * 4);  // (kept levels' tables at most: one a depth)
  int c = 0;
  for (std::size_t l = 0;; ++l) {
    const int depth = depth_b - int(l);
    const std::size_t at = l + 1;  // this depth's count (planned by the last runs)
    plan_.bind(11);
    if (l == 0) {
      bind_in_order({&in_[0], &in_[1], &in_[2], &in_[3], &in_[4], &key_[cur], &index_[cur], &start_, &cells_[0], &bmin_, &bmax_});
      finest_.use();
      finest_.set("u_count_at", unsigned(at));
      finest_.set("u_depth", depth);
      finest_.set("u_chunk_shift", 3 * low);
      dispatch_indirect(plan_, groups_of(at));
    } else {  // the parents of the finer depth's cells
      bind_in_order({&cells_[1 - c], &start_, &cells_[c]});
      merge_.use();
      merge_.set("u_count_at", unsigned(at));
      merge_.set("u_depth", depth);
      dispatch_indirect(plan_, groups_of(at));
    }
    // The level's points and, but at the chunk depth, the flags of the cells that begin a parent.
    const bool last = depth == kChunkDepth;
    GlProgram& level = last ? level_ : level_heads_;
    bind_in_order({&cells_[c], &out_[0], &out_[1], &out_[2], &out_[3], &out_[4], &chunk_first_, &chunk_radius_, &flag_});
    level.use();
    level.set("u_count_at", unsigned(at));
    level.set("u_chunk_shift", 3 * (depth - kChunkDepth));
    level.set("u_depth", depth);
    // (the last depth's: everything written is read back, or copied, next)
    dispatch_indirect(plan_, groups_of(at), last ? Visible::ToCopies : Visible::ToShaders);
    if (last) break;
    runs(at, depth - 1 == kChunkDepth);
    c = 1 - c;
  }

  // The plan: each depth's cells, the levels kept, where their points went; the grid's depth,
  // low corner and side copied after it; where the chunks' bounds stay here, the depth range
  // under the pose the last frame asked for (depth_range) after them, so that a frame under
  // the same pose reads nothing more.
  const bool ranged = !tables_on_host_ && range_pose_;
  plan_.copy(grid_buf_, 0, kPlanGrid * 4, kGridHead * 4);
  if (ranged) {
    reduce_range();
    plan_.copy(range_buf_, 0, kPlanRange * 4, 8);
  }
  std::uint32_t planned[kPlanRead];
  plan_.read(planned, (ranged ? kPlanRead : kPlanRange) * 4);
  lod_detail::Grid g;
  g.depth = int(planned[kPlanGrid]);
  for (std::size_t a = 0; a < 3; ++a) g.min[a] = double_at(planned + kPlanGrid + 2 + 2 * a);
  g.side = double_at(planned + kPlanGrid + 8);
  last_depth_ = g.depth;
  grid_min_ = {g.min[0], g.min[1], g.min[2]};
  grid_side_ = g.side;
  grid_finest_ = double_at(planned + kPlanGrid + 10);
  if (planned[kPlanGrown]) {  // the levels outgrew the output buffers, now large enough: once more
    out_points_ = 10 * n + kChunks;
    for (auto& b : out_) b.reserve(out_points_ * 4);
    again = true;
  }
  if (g.depth != depth_b) {  // the depth assumed was not the grid's: once more with the grid's
    ++depth_misses_;
    again = true;
  }
  if (again) return ok_status();
  count_.clear();
  base_.clear();
  depth_index_.clear();
  for (std::size_t l = 0; l < depths; ++l)
    if (planned[kPlanKeep + l + 1]) {
      count_.push_back(planned[l + 1]);
      base_.push_back(planned[kPlanFirst + l + 1]);
      depth_index_.push_back(std::uint32_t(l));
    }
  total_ = planned[kPlanTotal];

  if (ranged) {
    range_ = {std::bit_cast<float>(planned[kPlanRange]), std::bit_cast<float>(planned[kPlanRange + 1])};
    range_fresh_ = true;
  }

  // The chunk tables of the kept levels and the occupied chunks' bounds, read back where the
  // host chooses; else left here (the depth range from them: depth_range).
  const std::size_t levels = count_.size();
  std::vector<std::uint32_t> lo, hi, first, radius;
  std::vector<std::size_t> occupied;
  shape_.depth = g.depth;
  shape_.method = LodMethod::Sort;
  shape_.chunk_bounds.clear();
  shape_.device_chunks = 0;
  shape_.device_depth_range = nullptr;
  if (tables_on_host_) {
    lo.resize(3 * kChunks);
    hi.resize(3 * kChunks);
    bmin_.read(lo.data(), lo.size() * 4);
    bmax_.read(hi.data(), hi.size() * 4);
    first.resize(levels * kChunks);
    radius.resize(levels * kChunks);
    chunk_first_.read(first.data(), first.size() * 4);
    chunk_radius_.read(radius.data(), radius.size() * 4);
    for (std::size_t k = 0; k < kChunks; ++k)
      if (lo[3 * k] != ~0u) occupied.push_back(k);
    PX_ASSERT(occupied.size() == count_.back());  // the chunk depth: a cell a chunk
    for (std::size_t k : occupied) {
      Bounds b;
      for (std::size_t a = 0; a < 3; ++a) {
        b.min[a] = from_ordered(lo[3 * k + a]);
        b.max[a] = from_ordered(hi[3 * k + a]);
      }
      shape_.chunk_bounds.push_back(b);
    }
  } else {
    shape_.device_chunks = count_.back();  // (the chunk depth: a cell a chunk)
    shape_.device_depth_range = [this](const Display& d, const PointPose& pose) { return depth_range(d, pose); };
  }
  shape_.levels.resize(levels);  // (their arrays' memory kept from build to build)
  for (std::size_t j = 0; j < levels; ++j) {
    LodLevel& level = shape_.levels[j];
    lod_detail::clear_level(cloud, g.side / double(std::uint64_t(1) << (g.depth - int(depth_index_[j]))), level);
    if (tables_on_host_)
      for (std::size_t k : occupied) {
        level.chunk_begin.push_back(first[j * kChunks + k]);
        level.chunk_max_radius.push_back(std::bit_cast<float>(radius[j * kChunks + k]));
      }
    level.chunk_begin.push_back(std::uint32_t(count_[j]));
  }
  return ok_status();
}

void GpuLodBuilder::reduce_range() {
  // warp_plan.comp's depth range alone (no guard band; its background plane unused), over
  // every chunk slot's box, in the host's arithmetic (LodViewPoints, box_reach).
  const PointPose& pose = *range_pose_;
  range_buf_.reserve(32);
  bind_in_order({&bmin_, &bmax_});
  range_buf_.bind(15);
  range_plan_.use();
  range_plan_.set("u_slots", unsigned(kChunks));
  range_plan_.set("u_ordered", 1);
  range_plan_.set("u_posed", pose.identity() ? 0 : 1);
  range_plan_.set("u_r", std::span<const double>(pose.r));
  range_plan_.set("u_t", std::span<const double>(pose.t));
  range_plan_.set("u_distance", range_distance_);
  range_plan_.set("u_near", kNearPlaneM);
  range_plan_.set("u_parallel", range_parallel_ ? 1 : 0);
  range_plan_.set("u_join", 0.0f);
  range_plan_.set("u_guard", 0);
  dispatch(1, 1, 1, Visible::ToCopies);
}

std::pair<float, float> GpuLodBuilder::depth_range(const Display& d, const PointPose& pose) {
  const bool parallel = d.infinite_distance();
  const double distance = parallel ? 0.0 : d.viewing_distance_m;
  if (range_fresh_ && range_pose_ && *range_pose_ == pose && range_distance_ == distance && range_parallel_ == parallel)
    return range_;  // (read with the plan)
  // Another pose (or display) than the last frame's: reduced now and read back, 8 bytes, and
  // the next build's read with its plan.
  range_pose_ = pose;
  range_distance_ = distance;
  range_parallel_ = parallel;
  reduce_range();
  float q[2];
  range_buf_.read(q, sizeof q);
  range_ = {q[0], q[1]};
  range_fresh_ = true;
  return range_;
}

Lod GpuLodBuilder::read_points() const {
  Lod lod = shape_;
  std::array<std::vector<std::uint32_t>, 5> all;
  for (std::size_t k = 0; k < 5; ++k) {
    all[k].resize(total_);
    out_[k].read(all[k].data(), total_ * 4);
  }
  for (std::size_t l = 0; l < lod.levels.size(); ++l) {
    PointCloud& p = lod.levels[l].points;
    const std::size_t b = base_[l], m = count_[l];
    std::vector<float>* f[4] = {&p.x, &p.y, &p.z, &p.radius};
    for (std::size_t k = 0; k < 4; ++k) {
      f[k]->resize(m);
      std::memcpy(f[k]->data(), all[k].data() + b, m * 4);
    }
    p.color.assign(all[4].begin() + std::ptrdiff_t(b), all[4].begin() + std::ptrdiff_t(b + m));
  }
  return lod;
}

}  // namespace px
