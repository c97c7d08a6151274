// LodMethod::Sort: the points' Morton codes radix-sorted (with level 0, order_by_sort), or,
// without level 0, the sort by chunks (levels_by_chunks). The chunk keys' two builds are
// lod_chunk_keys.inc's; the build taken is chosen here at run time (chunk_keys_build).
#include <algorithm>
#include <array>
#include <bit>
#include <memory>

#include <sys/mman.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "core/cpu.h"
#include "lod/lod_internal.h"

namespace px::lod_detail {

Ordered order_by_sort(const PointCloud& cloud, const Grid& g) {
  const std::size_t n = cloud.size();
  std::vector<std::uint64_t> code(n);
  const double inv = 1.0 / g.cell();
  const std::uint32_t max_key = std::uint32_t((std::uint64_t(1) << g.depth) - 1);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 16384), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t i = r.begin(); i < r.end(); ++i)
      code[i] = morton(cell_key(cloud.x[i], g.min[0], inv, max_key), cell_key(cloud.y[i], g.min[1], inv, max_key),
                       cell_key(cloud.z[i], g.min[2], inv, max_key));
  });
  Ordered out;
  out.index.resize(n);
  for (std::size_t i = 0; i < n; ++i) out.index[i] = std::uint32_t(i);
  out.code = std::move(code);
  std::vector<std::uint64_t> code_tmp;
  std::vector<std::uint32_t> index_tmp;
  radix_sort(out.code, out.index, 3 * g.depth, code_tmp, index_tmp);
  return out;
}

namespace {

// Asks the kernel to back a large fresh array with 2 MiB pages (io/file_io.h's reserve_points
// does the same for clouds): first-touch faults are most of what filling it costs under a
// hypervisor. A hint: ignored where transparent huge pages are off.
void huge_pages(void* p, std::size_t bytes) {
  constexpr std::uintptr_t kHuge = std::uintptr_t(2) << 20;
  const std::uintptr_t a = (reinterpret_cast<std::uintptr_t>(p) + kHuge - 1) & ~(kHuge - 1);
  const std::uintptr_t b = (reinterpret_cast<std::uintptr_t>(p) + bytes) & ~(kHuge - 1);
  if (b > a) ::madvise(reinterpret_cast<void*>(a), b - a, MADV_HUGEPAGE);
}

// A point as the counting sort moves it: its payload travels with it, so a chunk reads its
// points in order from one array instead of gathering them from five; key: its finest cell's
// code within the chunk where that fits 32 bits (the table's index).
struct ChunkPoint {
  float x, y, z;
  Rgba8 color;
  float radius;  // 0 for input without radii
  std::uint32_t key;
};

// A chunk's levels as its own build leaves them, before they are laid out.
struct ChunkLevels {
  std::vector<LevelPoint> points;    // every depth's points, the finest first
  std::vector<std::uint32_t> begin;  // depth d's: [begin[B - d], begin[B - d + 1])
  std::vector<float> max_radius;     // per depth, the finest first
  Bounds bounds;                     // of the chunk's input points
};

// A finest cell as a chunk's table sums it: one cache line (a CellSum spans two). Its counts
// fit 32 bits in a chunk of fewer than kFineSumPoints points (255 a colour channel a point).
struct alignas(64) FineSum {
  float front;
  std::uint32_t all;
  std::uint32_t r = 0, g = 0, b = 0, n = 0;
  double x = 0, y = 0, z = 0, radius = 0;
};
constexpr std::size_t kFineSumPoints = std::size_t(1) << 24;

// One thread's scratch for building chunks.
struct ChunkWork {
  std::vector<std::uint64_t> occupied, summary;  // the table's bitmap, a bit a cell; a bit per word of it
  std::vector<std::uint32_t> slot;               // per cell code: its entry in fine (where occupied)
  std::vector<FineSum> fine;                     // the finest cells as met
  std::vector<CellSum> cells, coarser;           // Morton order
  std::vector<std::uint64_t> code, code_tmp;     // the sort's (octrees too deep for the table)
  std::vector<std::uint32_t> index, index_tmp;
};

}  // namespace

// What the sort by chunks keeps from one build to the next.
struct ChunkScratch {
  std::vector<std::vector<std::uint32_t>> block_count;  // per block of input points, per chunk
  std::vector<std::size_t> begin;                       // per chunk: its first point in chunk order
  std::vector<std::size_t> occupied;                    // the chunks with points
  std::unique_ptr<ChunkPoint[]> order;                  // points in chunk order
  std::size_t order_capacity = 0;
  std::vector<ChunkLevels> chunks;  // per occupied chunk
  tbb::enumerable_thread_specific<ChunkWork> work;
};

void ChunkScratchFree::operator()(ChunkScratch* s) const { delete s; }

namespace {

// The sort by chunks (Sort without level 0: frames that change, a still scan whose radii come
// from its cells). A counting sort moves every point, with its payload, into chunk order
// (two streaming passes over the input: the counts, then the moves, stable); each chunk then
// builds all its levels on its own, in cache, the chunks in parallel: every cell of every
// level lies in one chunk. Its finest cells come from a table indexed by the cell's code
// within the chunk (a bit per cell says it is occupied, so they are read back in Morton
// order without sorting; the points are visited in input order, so each cell sums them in
// the order the sort of every point would), or, for octrees too deep for a table, from a
// radix sort of the chunk's points. The levels are then laid out from the chunks' counts.
// The same levels and tight chunk bounds as sorting every point (cells_from_order), bit for
// bit.

// The finest cells of one chunk's points (p[0..m), input order) into w.cells[0..count) in
// Morton order (codes within the chunk), and the points' bounds. From the table (chunks not
// too deep for it), also the finest level's points (level_point at the finest cells' edge)
// into `level` (grown as build_chunk grows it) as the cells are read back, their largest
// radius into max_radius, and `leveled` set; with finest_only, w.cells is then not written
// (nothing merges them). The table's pass overwrites each point's key with its cell's entry.
// The bounds of p[0..m), m > 0: a loop of its own, its six extremes in registers (kept in an
// array in the table's pass, they went through the stack, each point's min and max waiting on
// the store of the point's before: perf annotate).
Bounds chunk_bounds(const ChunkPoint* p, std::size_t m) {
  float x0 = p[0].x, x1 = p[0].x, y0 = p[0].y, y1 = p[0].y, z0 = p[0].z, z1 = p[0].z;
  for (std::size_t i = 1; i < m; ++i) {
    x0 = std::min(x0, p[i].x);
    x1 = std::max(x1, p[i].x);
    y0 = std::min(y0, p[i].y);
    y1 = std::max(y1, p[i].y);
    z0 = std::min(z0, p[i].z);
    z1 = std::max(z1, p[i].z);
  }
  Bounds b;
  b.min = {x0, y0, z0};
  b.max = {x1, y1, z1};
  return b;
}

struct FinestCells {
  std::size_t count = 0;
  bool leveled = false;  // level and max_radius written
};
FinestCells chunk_finest_cells(ChunkPoint* p, std::size_t m, const Grid& g, bool finest_only, ChunkWork& w, Bounds& box,
                               std::vector<LevelPoint>& level, float& max_radius) {
  const int low = g.depth - kChunkDepth;
  const float slab = float(kLodFrontSlab * g.cell());
  // A chunk has at most as many cells as points. Both arrays only ever grow (they are
  // swapped level after level).
  if (w.cells.size() < m) w.cells.resize(m);
  if (w.coarser.size() < m) w.coarser.resize(m);
  CellSum* cells = w.cells.data();
  std::size_t count = 0;
  box = chunk_bounds(p, m);
  // A cell's sums: the points within its front slab, in input order.
  const auto add = [](CellSum& s, const ChunkPoint& q) {
    s.x += q.x;
    s.y += q.y;
    s.z += q.z;
    s.radius += q.radius;  // 0 without radii: the sum stays 0
    s.r += red(q.color);
    s.g += green(q.color);
    s.b += blue(q.color);
    ++s.n;
  };
  if (low <= kTableDepth && m < kFineSumPoints) {
    const std::size_t words = std::max<std::size_t>(1, (std::size_t(1) << (3 * low)) >> 6);
    if (w.occupied.size() < words) {  // all clear between chunks: each word is cleared as it is read
      w.occupied.assign(words, 0);
      w.summary.assign((words + 63) / 64, 0);
      w.slot.resize(std::size_t(1) << (3 * low));
    }
    if (w.fine.size() < m) w.fine.resize(m);
    std::uint64_t* occupied = w.occupied.data();
    std::uint64_t* summary = w.summary.data();
    std::uint32_t* slot = w.slot.data();
    FineSum* fine = w.fine.data();
    // Each cell's front and count, its entry numbered as met (and kept in the point's key,
    // so that the second pass reads its cell without the slot table).
    std::uint32_t met = 0;
    for (std::size_t i = 0; i < m; ++i) {
      ChunkPoint& q = p[i];
      const std::uint32_t c = q.key;
      const std::uint64_t bit = std::uint64_t(1) << (c & 63);
      if (occupied[c >> 6] & bit) {
        const std::uint32_t e = slot[c];
        q.key = e;
        FineSum& f = fine[e];
        f.front = std::max(f.front, q.z);
        ++f.all;
        continue;
      }
      occupied[c >> 6] |= bit;
      summary[c >> 12] |= std::uint64_t(1) << ((c >> 6) & 63);
      slot[c] = met;
      q.key = met;
      fine[met++] = FineSum{q.z, 1};
    }
    for (std::size_t i = 0; i < m; ++i) {  // the sums of the points within their cell's front slab, in input order
      const ChunkPoint& q = p[i];
      FineSum& f = fine[q.key];
      if (q.z < f.front - slab) continue;
      f.x += q.x;
      f.y += q.y;
      f.z += q.z;
      f.radius += q.radius;  // 0 without radii: the sum stays 0
      f.r += red(q.color);
      f.g += green(q.color);
      f.b += blue(q.color);
      ++f.n;
    }
    // The occupied cells in code order (Morton order), each's level point made as it is read.
    if (level.size() < met) level.resize(std::max<std::size_t>(met, 2 * level.size()));
    LevelPoint* out = level.data();
    const double edge = g.cell();
    float largest = 0;
    CellSum one;  // (finest_only: each cell here, not in w.cells)
    for (std::size_t sw = 0; sw < (words + 63) / 64; ++sw) {
      for (std::uint64_t sb = summary[sw]; sb; sb &= sb - 1) {
        const std::size_t word = sw * 64 + std::size_t(std::countr_zero(sb));
        for (std::uint64_t b = occupied[word]; b; b &= b - 1) {
          const std::size_t code = word * 64 + std::size_t(std::countr_zero(b));
          const FineSum& f = fine[slot[code]];
          CellSum& s = finest_only ? one : cells[count];
          s.code = code;
          s.front = f.front;
          s.x = f.x;
          s.y = f.y;
          s.z = f.z;
          s.radius = f.radius;
          s.r = f.r;
          s.g = f.g;
          s.b = f.b;
          s.n = f.n;
          s.all = f.all;
          LevelPoint& q = out[count++];
          put_level_point(q, s, edge);
          largest = std::max(largest, q.radius);
        }
        occupied[word] = 0;
      }
      summary[sw] = 0;
    }
    max_radius = largest;
    return {count, true};
  }
  // Too deep for a table: a radix sort of the codes (stable), then runs of equal codes.
  const double inv = 1.0 / g.cell();
  const std::uint32_t max_key = std::uint32_t((std::uint64_t(1) << g.depth) - 1), mask = (1u << low) - 1;
  w.code.resize(m);
  w.index.resize(m);
  for (std::size_t i = 0; i < m; ++i) {
    w.code[i] = lod_detail::morton(lod_detail::cell_key(p[i].x, g.min[0], inv, max_key) & mask,
                                   lod_detail::cell_key(p[i].y, g.min[1], inv, max_key) & mask,
                                   lod_detail::cell_key(p[i].z, g.min[2], inv, max_key) & mask);
    w.index[i] = std::uint32_t(i);
  }
  lod_detail::radix_sort(w.code, w.index, 3 * low, w.code_tmp, w.index_tmp);
  for (std::size_t i0 = 0; i0 < m;) {
    std::size_t i1 = i0 + 1;
    while (i1 < m && w.code[i1] == w.code[i0]) ++i1;
    CellSum& c = cells[count++];
    c = CellSum{w.code[i0]};
    for (std::size_t i = i0; i < i1; ++i) c.front = std::max(c.front, p[w.index[i]].z);
    c.all = i1 - i0;
    for (std::size_t i = i0; i < i1; ++i)
      if (p[w.index[i]].z >= c.front - slab) add(c, p[w.index[i]]);
    i0 = i1;
  }
  return {count, false};
}

// One chunk's levels, from its finest depth B to the chunk depth (one cell), or only depth B
// (finest_only), into out.
void build_chunk(ChunkPoint* p, std::size_t m, const Grid& g, bool finest_only, ChunkWork& w, ChunkLevels& out) {
  float finest_radius = 0;
  const FinestCells finest = chunk_finest_cells(p, m, g, finest_only, w, out.bounds, out.points, finest_radius);
  std::size_t cells = finest.count;
  out.begin.clear();
  out.max_radius.clear();
  std::size_t at = 0;
  for (int depth = g.depth;; --depth) {
    const double edge = g.side / double(std::uint64_t(1) << depth);
    out.begin.push_back(std::uint32_t(at));
    float max_radius = 0;
    if (depth == g.depth && finest.leveled) {  // made as the table was read back
      at = cells;
      max_radius = finest_radius;
    } else {
      if (out.points.size() < at + cells) out.points.resize(std::max(at + cells, 2 * out.points.size()));
      for (std::size_t i = 0; i < cells; ++i) {
        LevelPoint& q = out.points[at++];
        put_level_point(q, w.cells[i], edge);
        max_radius = std::max(max_radius, q.radius);
      }
    }
    out.max_radius.push_back(max_radius);
    if (depth == kChunkDepth || finest_only) break;
    cells = merge_children(w.cells.data(), cells, front_slab(g, depth - 1), w.coarser.data());
    w.cells.swap(w.coarser);
  }
  out.begin.push_back(std::uint32_t(at));
}

}  // namespace

bool have_v4() {
#if PX_LOD_HAVE_V4
  return use_x86_64_v4();
#else
  return false;
#endif
}

bool have_v3() {
#if PX_LOD_HAVE_V3
  return !have_v4() && use_x86_64_v3();
#else
  return false;
#endif
}

ChunkKeysBuild chunk_keys_build() {
#if PX_LOD_HAVE_V4
  if (have_v4()) return v4::chunk_keys;
#endif
#if PX_LOD_HAVE_V3
  if (have_v3()) return v3::chunk_keys;
#endif
  return base::chunk_keys;
}

// All voxel levels by chunks (above), or only the finest.
void levels_by_chunks(const PointCloud& cloud, const Grid& g, bool finest_only, std::vector<LodLevel>& old, Lod& lod,
                      LodBuilder::Scratch& s, const Progress& progress) {
  const std::size_t n = cloud.size();
  const int low = g.depth - kChunkDepth;  // key bits below a chunk, per axis
  constexpr std::size_t kChunks = std::size_t(1) << (3 * kChunkDepth);
  if (!s.chunks) s.chunks.reset(new ChunkScratch);
  ChunkScratch& cs = *s.chunks;
  // Per block of points, its count in each chunk; the offsets block after block within a chunk
  // keep the sort stable.
  const std::size_t blocks =
      std::min<std::size_t>(std::size_t(tbb::this_task_arena::max_concurrency()), std::max<std::size_t>(1, n / 65536));
  std::vector<std::vector<std::uint32_t>>& count = cs.block_count;
  count.resize(blocks);
  tbb::parallel_for(std::size_t(0), blocks, [&](std::size_t t) {
    count[t].assign(4 * kChunks, 0);
    ChunkKeys k;
    const lod_detail::ChunkKeysBuild chunk_keys = lod_detail::chunk_keys_build();
    for (std::size_t i = n * t / blocks, end = n * (t + 1) / blocks; i < end; i += kKeyBatch) {
      const std::size_t m = std::min(kKeyBatch, end - i);
      chunk_keys(cloud, i, m, g, k);
      // Four counts a chunk, a point in four to each: an increment in memory right after
      // another of the same count would wait for it (consecutive points share a chunk often,
      // in runs too short and irregular to count in a register).
      std::uint32_t* c = count[t].data();
      std::size_t j = 0;
      for (; j + 4 <= m; j += 4) {
        ++c[k.chunk[j]];
        ++c[kChunks + k.chunk[j + 1]];
        ++c[2 * kChunks + k.chunk[j + 2]];
        ++c[3 * kChunks + k.chunk[j + 3]];
      }
      for (; j < m; ++j) ++c[k.chunk[j]];
    }
    for (std::size_t q = 0; q < kChunks; ++q)
      count[t][q] += count[t][kChunks + q] + count[t][2 * kChunks + q] + count[t][3 * kChunks + q];
  });
  std::vector<std::size_t>& begin = cs.begin;
  begin.assign(kChunks + 1, 0);
  std::size_t sum = 0;
  for (std::size_t k = 0; k < kChunks; ++k) {
    begin[k] = sum;
    for (std::size_t t = 0; t < blocks; ++t) {
      const std::uint32_t c = count[t][k];
      count[t][k] = std::uint32_t(sum);
      sum += c;
    }
  }
  begin[kChunks] = sum;
  std::vector<std::size_t>& occupied = cs.occupied;
  occupied.clear();
  std::size_t largest = 0;
  for (std::size_t k = 0; k < kChunks; ++k)
    if (begin[k + 1] > begin[k]) {
      occupied.push_back(k);
      largest = std::max(largest, begin[k + 1] - begin[k]);
    }
  // The chunks in groups of consecutive ones, each group's points moved and built before the
  // next: a build done once (a still scan) holds a sixth of the points at a time (4 bytes a
  // point), for more passes over the keys; one kept from frame to frame, all of them at once.
  const std::size_t cap = s.once ? std::max(largest, n / 6 + 1) : n;
  if (cs.order_capacity < cap) {  // every entry is written before it is read: not zeroed
    cs.order.reset(new ChunkPoint[cap]);
    cs.order_capacity = cap;
    huge_pages(cs.order.get(), cap * sizeof(ChunkPoint));
  }
  ChunkPoint* order = cs.order.get();
  if (cs.chunks.size() < occupied.size()) cs.chunks.resize(occupied.size());
  const bool has_radius = !cloud.radius.empty();
  for (std::size_t c0 = 0; c0 < occupied.size();) {
    std::size_t c1 = c0 + 1;
    while (c1 < occupied.size() && begin[occupied[c1] + 1] - begin[occupied[c0]] <= cap) ++c1;
    const std::size_t k0 = occupied[c0], k1 = occupied[c1 - 1] + 1, base = begin[k0];
    tbb::parallel_for(std::size_t(0), blocks, [&](std::size_t t) {
      std::uint32_t* at = count[t].data();
      ChunkKeys k;
      const lod_detail::ChunkKeysBuild chunk_keys = lod_detail::chunk_keys_build();
      // The arrays as plain pointers: through the cloud's vectors, the compiler loads each
      // array's address again after every point's stores (they might have changed it).
      const float *const x = cloud.x.data(), *const y = cloud.y.data(), *const z = cloud.z.data();
      const Rgba8* const color = cloud.color.data();
      const float* const radius = has_radius ? cloud.radius.data() : nullptr;
      ChunkPoint* const to = order;
      const std::size_t first = base, lo = k0, hi = k1;
      for (std::size_t i0 = n * t / blocks, end = n * (t + 1) / blocks; i0 < end; i0 += kKeyBatch) {
        const std::size_t m = std::min(kKeyBatch, end - i0);
        chunk_keys(cloud, i0, m, g, k);
        // Each point's place first (the increments wait on each other where consecutive points
        // share a chunk), then the moves, which do not.
        std::uint32_t place[kKeyBatch];
        for (std::size_t j = 0; j < m; ++j) {
          const std::uint32_t c = k.chunk[j];
          place[j] = c >= lo && c < hi ? at[c]++ : ~0u;
        }
        for (std::size_t j = 0; j < m; ++j) {
          if (place[j] == ~0u) continue;
          const std::size_t i = i0 + j;
          ChunkPoint& q = to[place[j] - first];
          q.x = x[i];
          q.y = y[i];
          q.z = z[i];
          q.color = color[i];
          q.radius = radius ? radius[i] : 0.0f;
          q.key = k.key[j];
        }
      }
    });
    tbb::parallel_for(c0, c1, [&](std::size_t c) {
      const std::size_t k = occupied[c];
      build_chunk(order + (begin[k] - base), begin[k + 1] - begin[k], g, finest_only, cs.work.local(), cs.chunks[c]);
    });
    if (progress) progress(begin[k1], n);
    c0 = c1;
  }
  if (s.once) {  // no next build to keep it for: freed before the levels are laid out
    cs.order.reset();
    cs.order_capacity = 0;
    cs.work.clear();
  }
  // The levels: every depth from B to the chunk depth, less those that merge less than a tenth
  // of the points of the finer one kept (fold_levels' rule); each chunk's points copied to its
  // place in each.
  const std::vector<ChunkLevels>& chunks = cs.chunks;
  const std::size_t chunk_count = occupied.size(), depths = finest_only ? 1 : std::size_t(low) + 1;
  std::array<std::size_t, kMaxDepth + 1> kept;  // depth index (B - d) of each level, finest first
  std::size_t levels = 0;
  for (std::size_t l = 0, finer = 0; l < depths; ++l) {
    std::size_t points = 0;
    for (std::size_t c = 0; c < chunk_count; ++c) points += chunks[c].begin[l + 1] - chunks[c].begin[l];
    if (l + 1 == depths || levels == 0 || double(points) < 0.9 * double(finer)) {
      kept[levels++] = l;
      finer = points;
    }
  }
  for (std::size_t j = 0; j < levels; ++j) {
    const std::size_t l = kept[j];
    lod.levels.push_back(j < old.size() ? std::move(old[j]) : LodLevel{});
    LodLevel& level = lod.levels.back();
    clear_level(cloud, g.side / double(std::uint64_t(1) << (g.depth - int(l))), level);
    level.chunk_begin.resize(chunk_count + 1);
    level.chunk_max_radius.resize(chunk_count);
    std::uint32_t at = 0;
    for (std::size_t c = 0; c < chunk_count; ++c) {
      level.chunk_begin[c] = at;
      level.chunk_max_radius[c] = chunks[c].max_radius[l];
      at += chunks[c].begin[l + 1] - chunks[c].begin[l];
    }
    level.chunk_begin[chunk_count] = at;
    PointCloud& p = level.points;
    for (auto* v : {&p.x, &p.y, &p.z, &p.radius}) v->resize(at);
    p.color.resize(at);
  }
  tbb::parallel_for(std::size_t(0), chunk_count, [&](std::size_t c) {
    for (std::size_t j = 0; j < levels; ++j) {
      const std::size_t l = kept[j];
      PointCloud& p = lod.levels[j].points;
      const std::size_t to = lod.levels[j].chunk_begin[c];
      const LevelPoint* q = chunks[c].points.data() + chunks[c].begin[l];
      for (std::size_t i = 0, m = chunks[c].begin[l + 1] - chunks[c].begin[l]; i < m; ++i) {
        p.x[to + i] = q[i].x;
        p.y[to + i] = q[i].y;
        p.z[to + i] = q[i].z;
        p.color[to + i] = q[i].color;
        p.radius[to + i] = q[i].radius;
      }
    }
  });
  s.chunk_points.resize(chunk_count);
  for (std::size_t c = 0; c < chunk_count; ++c) {
    lod.chunk_bounds.push_back(chunks[c].bounds);
    s.chunk_points[c] = begin[occupied[c] + 1] - begin[occupied[c]];
  }
  if (s.once) cs.chunks.clear();
}

}  // namespace px::lod_detail
