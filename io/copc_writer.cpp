// The COPC writer: the LAS writer's records, an octree over their integers by one sort on a
// Morton code, the nodes' records gathered in file order and compressed as variable chunks
// (io/laz_writer.h), then the header with the COPC info VLR and the hierarchy EVLR.
#include "io/copc_writer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <map>
#include <utility>

#include <tbb/blocked_range.h>
#include <tbb/concurrent_vector.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/parallel_sort.h>

#include "io/file_io.h"
#include "io/laz_writer.h"

namespace px {
namespace {

constexpr int kCodeBits = 21;  // Morton code bits an axis (63 in all): level 14's 128 cells an edge
constexpr int kGridBits = 7;   // log2(kCopcGridCells)
static_assert(kCopcGridCells == 1 << kGridBits && kCopcMaxLevel == kCodeBits - kGridBits);
constexpr std::size_t kHeader14 = 375, kVlrHeader = 54, kInfoBytes = 160, kEvlrHeader = 60, kEntryBytes = 32;
constexpr std::size_t kGpsAt = 22;           // formats 6-7: the GPS time's byte in a record
constexpr std::size_t kSerialEntries = 1 << 16;  // a subtree this small is built on one thread
constexpr std::size_t kPlaceBlocks = 64;         // blocks of the cloud placing its records in node order

template <typename T>
void store(char* p, T v) {
  std::memcpy(p, &v, sizeof v);
}
template <typename T>
void put(std::vector<char>& out, T v) {
  const auto* p = reinterpret_cast<const char*>(&v);
  out.insert(out.end(), p, p + sizeof v);
}
template <typename T>
T load(const char* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

// 21 bits to every third bit of 63, and back (bit 0 of a code is x's, 1 y's, 2 z's).
std::uint64_t spread(std::uint64_t v) {
  v &= 0x1FFFFF;
  v = (v | v << 32) & 0x1F00000000FFFFull;
  v = (v | v << 16) & 0x1F0000FF0000FFull;
  v = (v | v << 8) & 0x100F00F00F00F00Full;
  v = (v | v << 4) & 0x10C30C30C30C30C3ull;
  v = (v | v << 2) & 0x1249249249249249ull;
  return v;
}
std::uint32_t compact(std::uint64_t v) {
  v &= 0x1249249249249249ull;
  v = (v ^ (v >> 2)) & 0x10C30C30C30C30C3ull;
  v = (v ^ (v >> 4)) & 0x100F00F00F00F00Full;
  v = (v ^ (v >> 8)) & 0x1F0000FF0000FFull;
  v = (v ^ (v >> 16)) & 0x1F00000000FFFFull;
  v = (v ^ (v >> 32)) & 0x1FFFFF;
  return std::uint32_t(v);
}

// A point's place in the cube's finest grid (2^21 cells an edge), and its record.
struct Entry {
  std::uint64_t code = 0;
  std::uint32_t index = 0;
};

// A node: its Morton prefix (level 3L bits of its points' codes) and its points, a range of
// the entries.
struct NodeSpan {
  int level = 0;
  std::uint64_t prefix = 0;
  std::size_t begin = 0, count = 0;
};

// Builds the octree over entries sorted by code: each node's points end up a contiguous range
// of them (its sample first, then its children's, each in Morton order). scratch holds as
// many entries (a node's range of it is the node's own: subtrees run side by side).
class Octree {
 public:
  Octree(Entry* entries, Entry* scratch, std::uint32_t leaf_points) : e_(entries), scratch_(scratch), leaf_(leaf_points) {}

  // The node (level, prefix) over entries [b, e), all inside its cube.
  void build(int level, std::uint64_t prefix, std::size_t b, std::size_t e) {
    const std::size_t n = e - b;
    if (n <= leaf_ || level == kCopcMaxLevel) {
      nodes_.push_back({level, prefix, b, n});
      return;
    }
    // Level L's cells: the codes' bits above the lowest 3s, s = 21 - L - 7; the cell's point
    // nearest its centre (in the finest grid, doubled: centre 2^s - 1) is kept, the rest
    // move after the kept ones, in their order.
    const int s = kCodeBits - level - kGridBits;
    const std::uint64_t low = (std::uint64_t(1) << (3 * s)) - 1;
    const std::int64_t centre = (std::int64_t(1) << s) - 1;
    auto distance = [&](std::uint64_t code) {
      const std::uint64_t c = code & low;
      const std::int64_t u = 2 * std::int64_t(compact(c)) - centre, v = 2 * std::int64_t(compact(c >> 1)) - centre,
                         w = 2 * std::int64_t(compact(c >> 2)) - centre;
      return u * u + v * v + w * w;
    };
    std::size_t kept = b, rest = b;
    for (std::size_t i = b; i < e;) {
      const std::uint64_t cell = e_[i].code >> (3 * s);
      std::size_t best = i, j = i + 1;
      std::int64_t best_d = distance(e_[i].code);
      for (; j < e && (e_[j].code >> (3 * s)) == cell; ++j)
        if (const std::int64_t d = distance(e_[j].code); d < best_d) best = j, best_d = d;
      const Entry keep = e_[best];
      for (std::size_t k = i; k < j; ++k)
        if (k != best) scratch_[rest++] = e_[k];
      e_[kept++] = keep;  // (kept <= i: nothing unread is overwritten)
      i = j;
    }
    std::copy(scratch_ + b, scratch_ + rest, e_ + kept);
    nodes_.push_back({level, prefix, b, kept - b});
    // The children: runs of the next 3 bits, in order.
    const int cs = 3 * (kCodeBits - level - 1);
    std::size_t at[9];
    at[0] = kept;
    for (unsigned o = 0; o < 8; ++o)
      at[o + 1] = std::size_t(std::partition_point(e_ + at[o], e_ + e, [&](const Entry& x) { return ((x.code >> cs) & 7) <= o; }) - e_);
    auto child = [&](std::size_t o) {
      if (at[o + 1] > at[o]) build(level + 1, prefix << 3 | o, at[o], at[o + 1]);
    };
    if (e - kept > kSerialEntries) tbb::parallel_for(std::size_t(0), std::size_t(8), child);
    else for (std::size_t o = 0; o < 8; ++o) child(o);
  }

  // The nodes in file order: coarse levels first, each level's in Morton order.
  std::vector<NodeSpan> nodes() const {
    std::vector<NodeSpan> out(nodes_.begin(), nodes_.end());
    std::sort(out.begin(), out.end(), [](const NodeSpan& a, const NodeSpan& b) {
      return a.level != b.level ? a.level < b.level : a.prefix < b.prefix;
    });
    return out;
  }

 private:
  Entry* e_;
  Entry* scratch_;
  std::uint32_t leaf_;
  tbb::concurrent_vector<NodeSpan> nodes_;
};

// An EVLR's 60-byte header: reserved, user id, record id, bytes after the header, description.
std::vector<char> evlr_header(const char* user_id, std::uint16_t record_id, std::uint64_t bytes, const char* description) {
  std::vector<char> h(kEvlrHeader, 0);
  std::memcpy(h.data() + 2, user_id, std::strlen(user_id));
  store(h.data() + 18, record_id);
  store(h.data() + 20, bytes);
  std::memcpy(h.data() + 28, description, std::strlen(description));
  return h;
}

// A hierarchy entry: a node's (points > 0) or a pointer to a page (points -1, offset and
// bytes the page's).
struct HierarchyEntry {
  int level = 0;
  std::uint64_t prefix = 0;  // the key's Morton prefix (3 x level bits)
  std::uint64_t offset = 0;
  std::int32_t bytes = 0, points = 0;
};

void put_entry(std::vector<char>& out, const HierarchyEntry& h) {
  put<std::int32_t>(out, h.level);
  put<std::int32_t>(out, std::int32_t(compact(h.prefix)));
  put<std::int32_t>(out, std::int32_t(compact(h.prefix >> 1)));
  put<std::int32_t>(out, std::int32_t(compact(h.prefix >> 2)));
  put<std::uint64_t>(out, h.offset);
  put<std::int32_t>(out, h.bytes);
  put<std::int32_t>(out, h.points);
}

// The shallowest level P (1 to depth) whose subtrees' pages and the root page (levels under P
// and a pointer a subtree) each hold at most `most` entries; else the P whose largest page is
// smallest.
int choose_page_level(const std::vector<HierarchyEntry>& entries, std::uint32_t most, int depth) {
  int best = 1;
  std::size_t best_largest = std::numeric_limits<std::size_t>::max();
  for (int P = 1; P <= depth; ++P) {
    std::map<std::uint64_t, std::size_t> subtree;
    std::size_t root = 0;
    for (const HierarchyEntry& h : entries) {
      if (h.level < P) ++root;
      else ++subtree[h.prefix >> (3 * (h.level - P))];
    }
    std::size_t largest = root + subtree.size();
    for (const auto& [key, n] : subtree) largest = std::max(largest, n);
    if (largest <= most) return P;
    if (largest < best_largest) best = P, best_largest = largest;
  }
  return best;
}

// A file's bytes in three parts: all before the point data, the point data, the hierarchy EVLR.
struct Encoded {
  std::vector<char> head, points, hierarchy;
};

StatusOr<Encoded> encode(const PointCloud& cloud, const CopcWriteOptions& options, const std::string& name, CopcWritePlan& plan) {
  if (options.leaf_points == 0 || options.page_entries == 0)
    return Status::error(name + ": COPC leaf_points and page_entries must be at least 1");
  if (cloud.size() > std::numeric_limits<std::uint32_t>::max())
    return Status::error(name + ": " + std::to_string(cloud.size()) + " points: the COPC writer takes at most 2^32 - 1");
  LasWriteOptions lo;
  lo.las14 = true;
  lo.global_encoding = options.global_encoding;
  lo.vlrs.push_back({"copc", 1, "COPC info", std::vector<char>(kInfoBytes, 0)});
  lo.vlrs.insert(lo.vlrs.end(), options.vlrs.begin(), options.vlrs.end());
  PX_ASSIGN_OR_RETURN(LasRecords r, las_records(cloud, lo, name));
  const std::size_t n = cloud.size(), R = r.plan.record_length;
  const Quantization& q = r.plan.quantization;

  // The cube: the bounds' centre, half their largest extent (file coordinates, as the header's).
  CopcInfo& info = plan.info;
  double half = 0.0;
  for (std::size_t k = 0; k < 3; ++k) {
    const double lo_k = double(r.lo[k]) * q.scale[k] + q.offset[k], hi_k = double(r.hi[k]) * q.scale[k] + q.offset[k];
    info.center[k] = 0.5 * (lo_k + hi_k);
    half = std::max({half, 0.5 * (hi_k - lo_k), q.scale[k]});  // (a cube of one point: a step across)
  }
  info.halfsize = half;
  info.spacing = 2.0 * half / kCopcGridCells;

  // Each point's Morton code in the cube's finest grid, sorted (ties by record: the order is the cloud's).
  std::vector<Entry> entries(n);
  const double cells = double(1u << kCodeBits);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1 << 16), [&](const tbb::blocked_range<std::size_t>& b) {
    for (std::size_t i = b.begin(); i < b.end(); ++i) {
      const char* p = r.records.data() + i * R;
      std::uint64_t code = 0;
      for (std::size_t k = 0; k < 3; ++k) {
        const double v = double(load<std::int32_t>(p + 4 * k)) * q.scale[k] + q.offset[k];
        const double t = std::floor((v - (info.center[k] - half)) / (2.0 * half) * cells);
        code |= spread(std::uint64_t(std::clamp(t, 0.0, cells - 1.0))) << k;
      }
      entries[i] = {code, std::uint32_t(i)};
    }
  });
  tbb::parallel_sort(entries.begin(), entries.end(),
                     [](const Entry& a, const Entry& b) { return a.code != b.code ? a.code < b.code : a.index < b.index; });
  std::vector<Entry> scratch(n);
  Octree tree(entries.data(), scratch.data(), options.leaf_points);
  tree.build(0, 0, 0, n);
  std::vector<Entry>().swap(scratch);
  const std::vector<NodeSpan> nodes = tree.nodes();

  // The records in file order: node after node.
  std::vector<std::uint64_t> points(nodes.size()), first(nodes.size());
  std::uint64_t at = 0;
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    if (nodes[i].count > std::uint64_t(std::numeric_limits<std::int32_t>::max()))
      return Status::error(name + ": an octree node of " + std::to_string(nodes[i].count) +
                           " points (coincident within its cells), more than a COPC entry holds (2^31 - 1)");
    points[i] = nodes[i].count;
    first[i] = at;
    at += nodes[i].count;
    plan.depth = std::max(plan.depth, nodes[i].level);
    plan.largest_node = std::max<std::uint64_t>(plan.largest_node, nodes[i].count);
  }
  // Each point's node; then the records node after node, each node's in the cloud's order:
  // the cloud in blocks, each block's points counted by node, then placed after the blocks before.
  std::vector<std::uint32_t> node_of(n);
  tbb::parallel_for(std::size_t(0), nodes.size(), [&](std::size_t i) {
    for (std::size_t k = 0; k < nodes[i].count; ++k) node_of[entries[nodes[i].begin + k].index] = std::uint32_t(i);
  });
  std::vector<Entry>().swap(entries);
  const std::size_t blocks = std::min<std::size_t>(kPlaceBlocks, (n + kSerialEntries - 1) / kSerialEntries), N = nodes.size();
  const std::size_t per_block = (n + blocks - 1) / blocks;
  std::vector<std::uint64_t> cursor(blocks * N, 0);  // a block's points in each node, then where its next one goes
  tbb::parallel_for(std::size_t(0), blocks, [&](std::size_t k) {
    for (std::size_t i = k * per_block; i < std::min(n, (k + 1) * per_block); ++i) ++cursor[k * N + node_of[i]];
  });
  for (std::size_t j = 0; j < N; ++j) {
    std::uint64_t pos = first[j];
    for (std::size_t k = 0; k < blocks; ++k) pos += std::exchange(cursor[k * N + j], pos);
  }
  std::vector<char> ordered(n * R);
  tbb::parallel_for(std::size_t(0), blocks, [&](std::size_t k) {
    for (std::size_t i = k * per_block; i < std::min(n, (k + 1) * per_block); ++i)
      std::memcpy(ordered.data() + cursor[k * N + node_of[i]]++ * R, r.records.data() + i * R, R);
  });
  std::vector<std::uint32_t>().swap(node_of);
  info.gps_min = info.gps_max = 0.0;
  if (cloud.gps_time.size() == n) {
    const auto [lo_t, hi_t] = std::minmax_element(cloud.gps_time.begin(), cloud.gps_time.end());
    info.gps_min = *lo_t, info.gps_max = *hi_t;
  }
  std::vector<char>().swap(r.records);

  // The point data, then the header that precedes it (its size known first: the chunk table's offset).
  const std::size_t data_offset = las_head(r, lo, {}).size() + laszip_vlr_bytes(r.plan.format, R);
  StatusOr<LazOutput> laz = encode_laz_variable(ordered, r.plan.format, R, data_offset, points);
  if (!laz.ok()) return Status::error(name + ": " + laz.status().message());
  std::vector<char>().swap(ordered);
  Encoded e;
  e.head = las_head(r, lo, laz.value().vlr);
  e.points = std::move(laz.value().points);

  // The hierarchy: each node's entry; one page, or pages of the subtrees at a level (their
  // pages first, the root page last: it points to them).
  std::vector<HierarchyEntry> entries_out(nodes.size());
  std::uint64_t offset = data_offset + 8;
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    const std::uint64_t bytes = laz.value().chunk_bytes[i];
    if (bytes > std::uint64_t(std::numeric_limits<std::int32_t>::max()))
      return Status::error(name + ": an octree node of " + std::to_string(bytes) + " bytes, more than a COPC entry holds (2^31 - 1)");
    entries_out[i] = {nodes[i].level, nodes[i].prefix, offset, std::int32_t(bytes), std::int32_t(nodes[i].count)};
    offset += bytes;
  }
  const std::uint64_t evlr = e.head.size() + e.points.size();
  const int page_level = nodes.size() > options.page_entries ? choose_page_level(entries_out, options.page_entries, plan.depth) : 0;
  std::vector<char> pages;
  std::vector<HierarchyEntry> root;
  if (page_level == 0) {
    root = entries_out;
  } else {
    // Entries are in file order (level, then Morton): a subtree's are found by its key's prefix.
    std::vector<std::pair<std::uint64_t, std::vector<HierarchyEntry>>> subtrees;  // key prefix at page_level, entries
    std::map<std::uint64_t, std::size_t> index_of;
    for (const HierarchyEntry& h : entries_out) {
      if (h.level < page_level) {
        root.push_back(h);
        continue;
      }
      const std::uint64_t key = h.prefix >> (3 * (h.level - page_level));
      auto [it, fresh] = index_of.try_emplace(key, subtrees.size());
      if (fresh) subtrees.push_back({key, {}});
      subtrees[it->second].second.push_back(h);
    }
    for (const auto& [key, list] : subtrees) {
      const std::uint64_t page_at = evlr + kEvlrHeader + pages.size();
      for (const HierarchyEntry& h : list) put_entry(pages, h);
      root.push_back({page_level, key, page_at, std::int32_t(kEntryBytes * list.size()), -1});
    }
    plan.pages = subtrees.size();
  }
  plan.pages += 1;
  plan.page_level = page_level;
  info.root_offset = evlr + kEvlrHeader + pages.size();
  info.root_bytes = kEntryBytes * root.size();
  for (const HierarchyEntry& h : root) put_entry(pages, h);
  e.hierarchy = evlr_header("copc", 1000, pages.size(), "COPC hierarchy");
  e.hierarchy.insert(e.hierarchy.end(), pages.begin(), pages.end());

  // The header's EVLR fields and the info VLR's bytes (its place: the first VLR, after the header).
  store(e.head.data() + 235, evlr);
  store(e.head.data() + 243, std::uint32_t(1));
  char* v = e.head.data() + kHeader14 + kVlrHeader;
  for (std::size_t k = 0; k < 3; ++k) store(v + 8 * k, info.center[k]);
  store(v + 24, info.halfsize);
  store(v + 32, info.spacing);
  store(v + 40, info.root_offset);
  store(v + 48, info.root_bytes);
  store(v + 56, info.gps_min);
  store(v + 64, info.gps_max);
  plan.nodes = nodes.size();
  plan.las = std::move(r.plan);
  return e;
}

}  // namespace

StatusOr<std::vector<char>> encode_copc(const PointCloud& cloud, const CopcWriteOptions& options, const std::string& name,
                                        CopcWritePlan* plan_out) {
  CopcWritePlan plan;
  PX_ASSIGN_OR_RETURN(Encoded e, encode(cloud, options, name, plan));
  if (plan_out) *plan_out = std::move(plan);
  e.head.insert(e.head.end(), e.points.begin(), e.points.end());
  e.head.insert(e.head.end(), e.hierarchy.begin(), e.hierarchy.end());
  return std::move(e.head);
}

Status write_copc(const std::string& path, const PointCloud& cloud, const CopcWriteOptions& options, CopcWritePlan* plan_out) {
  CopcWritePlan plan;
  PX_ASSIGN_OR_RETURN(const Encoded e, encode(cloud, options, path, plan));
  if (plan_out) *plan_out = std::move(plan);
  return write_file_atomic(path, [&](std::FILE* f) -> Status {
    std::fwrite(e.head.data(), 1, e.head.size(), f);
    std::fwrite(e.points.data(), 1, e.points.size(), f);
    std::fwrite(e.hierarchy.data(), 1, e.hierarchy.size(), f);
    return ok_status();
  });
}

}  // namespace px
