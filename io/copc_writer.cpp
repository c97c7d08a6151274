// The COPC writer: the LAS writer's records, an octree over their integers by one sort on a
// Morton code, the nodes' records gathered in file order and compressed as variable chunks
// (io/laz_writer.h), then the header with the COPC info VLR and the hierarchy EVLR.
#include "io/copc_writer.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <map>
#include <string>
#include <utility>

#include <unistd.h>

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

// The hierarchy EVLR of entries (in file order) that starts at byte evlr: one page, or (more
// entries than page_entries) pages of the subtrees at a level (their pages first, the root
// page last: it points to them). Sets plan's pages and page_level and info's root page.
std::vector<char> hierarchy_evlr(const std::vector<HierarchyEntry>& entries, std::uint64_t evlr, std::uint32_t page_entries,
                                 int depth, CopcWritePlan& plan) {
  const int page_level = entries.size() > page_entries ? choose_page_level(entries, page_entries, depth) : 0;
  std::vector<char> pages;
  std::vector<HierarchyEntry> root;
  plan.pages = 0;
  if (page_level == 0) {
    root = entries;
  } else {
    // Entries are in file order (level, then Morton): a subtree's are found by its key's prefix.
    std::vector<std::pair<std::uint64_t, std::vector<HierarchyEntry>>> subtrees;  // key prefix at page_level, entries
    std::map<std::uint64_t, std::size_t> index_of;
    for (const HierarchyEntry& h : entries) {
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
  plan.info.root_offset = evlr + kEvlrHeader + pages.size();
  plan.info.root_bytes = kEntryBytes * root.size();
  for (const HierarchyEntry& h : root) put_entry(pages, h);
  const std::vector<char> h = evlr_header("copc", 1000, pages.size(), "COPC hierarchy");
  std::vector<char> out(h.size() + pages.size());
  std::copy(h.begin(), h.end(), out.begin());
  std::copy(pages.begin(), pages.end(), out.begin() + std::ptrdiff_t(h.size()));
  return out;
}

// The header's EVLR fields (one EVLR at evlr) and the info VLR's bytes (its place: the first
// VLR, after the header).
void patch_head(std::vector<char>& head, std::uint64_t evlr, const CopcInfo& info) {
  store(head.data() + 235, evlr);
  store(head.data() + 243, std::uint32_t(1));
  char* v = head.data() + kHeader14 + kVlrHeader;
  for (std::size_t k = 0; k < 3; ++k) store(v + 8 * k, info.center[k]);
  store(v + 24, info.halfsize);
  store(v + 32, info.spacing);
  store(v + 40, info.root_offset);
  store(v + 48, info.root_bytes);
  store(v + 56, info.gps_min);
  store(v + 64, info.gps_max);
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
  e.hierarchy = hierarchy_evlr(entries_out, evlr, options.page_entries, plan.depth, plan);
  patch_head(e.head, evlr, info);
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

// CopcStreamWriter.

std::size_t CopcStreamWriter::KeyHash::operator()(const CopcKey& k) const {
  return std::size_t(k.level) * 0x9E3779B97F4A7C15ull ^ std::size_t(k.x) * 0xC2B2AE3D27D4EB4Full ^
         std::size_t(k.y) * 0x165667B19E3779F9ull ^ std::size_t(k.z) * 0x27D4EB2F165667C5ull;
}

namespace {

constexpr std::size_t kStreamBase[3] = {30, 36, 38};  // formats 6, 7, 8: the record's bytes

// A stream file's head: the header and VLRs (the COPC info VLR's bytes and the EVLR fields
// zero until finish patches them).
std::vector<char> stream_head(const CopcStreamHeader& h, std::size_t record_length, std::uint64_t count,
                              const std::array<std::int64_t, 3>& lo, const std::array<std::int64_t, 3>& hi,
                              const std::array<std::uint64_t, 15>& by_return, std::span<const char> laszip) {
  LasRecords r;
  r.plan.format = h.format;
  r.plan.version_minor = 4;
  r.plan.record_length = record_length;
  r.plan.quantization = h.quantization;
  r.count = count;
  r.lo = lo, r.hi = hi, r.by_return = by_return;
  LasWriteOptions o;
  o.las14 = true;
  o.global_encoding = h.global_encoding;
  o.vlrs.push_back({"copc", 1, "COPC info", std::vector<char>(kInfoBytes, 0)});
  o.vlrs.insert(o.vlrs.end(), h.vlrs.begin(), h.vlrs.end());
  return las_head(r, o, laszip);
}

// What a node's records add to the header: the integers' bounds, the returns, the GPS range.
struct NodeFacts {
  std::array<std::int64_t, 3> lo{}, hi{};
  std::array<std::uint64_t, 15> by_return{};
  double gps_min = 0.0, gps_max = 0.0;
};

}  // namespace

StatusOr<CopcStreamWriter> CopcStreamWriter::open(const std::string& path, const CopcStreamHeader& header) {
  if (header.format < 6 || header.format > 8)
    return Status::error(path + ": COPC point format " + std::to_string(header.format) + " (6, 7 or 8)");
  if (!(header.halfsize > 0.0) || !std::isfinite(header.halfsize))
    return Status::error(path + ": the COPC cube's half edge must be positive and finite, not " + std::to_string(header.halfsize));
  for (std::size_t k = 0; k < 3; ++k)
    if (!(header.quantization.scale[k] > 0.0) || !std::isfinite(header.quantization.scale[k]) ||
        !std::isfinite(header.quantization.offset[k]) || !std::isfinite(header.center[k]))
      return Status::error(path + ": the COPC header's scale, offset and centre must be finite, scales positive");
  if (header.page_entries == 0) return Status::error(path + ": COPC page_entries must be at least 1");
  for (const LasVlrBytes& v : header.vlrs)
    if (v.data.size() > 0xFFFF || v.user_id.size() > 16 || v.description.size() > 32)
      return Status::error(path + ": VLR \"" + v.user_id + "\" " + std::to_string(v.record_id) + " does not fit a VLR header (" +
                           std::to_string(v.data.size()) + " bytes)");
  CopcStreamWriter w;
  w.path_ = path;
  w.header_ = header;
  w.record_length_ = kStreamBase[header.format - 6];
  StatusOr<std::vector<char>> laszip = laszip_vlr_variable(header.format, w.record_length_);
  if (!laszip.ok()) return Status::error(path + ": " + laszip.status().message());
  w.laszip_ = std::move(laszip.value());
  const std::vector<char> head = stream_head(header, w.record_length_, 0, {}, {}, {}, w.laszip_);
  w.data_offset_ = head.size();
  w.tmp_ = path + ".tmp-" + std::to_string(::getpid());
  w.file_ = std::fopen(w.tmp_.c_str(), "wb");
  if (!w.file_) return Status::error(path + ": cannot write: " + std::strerror(errno));
  const char table_offset[8] = {};
  std::fwrite(head.data(), 1, head.size(), w.file_);
  std::fwrite(table_offset, 1, 8, w.file_);  // the chunk table's offset, known at finish
  w.at_ = w.data_offset_ + 8;
  if (std::ferror(w.file_)) return w.fail(path + ": write failed (disk full?)");
  return w;
}

CopcStreamWriter::CopcStreamWriter(CopcStreamWriter&& o) noexcept
    : path_(std::move(o.path_)), tmp_(std::move(o.tmp_)), file_(std::exchange(o.file_, nullptr)), failed_(o.failed_),
      header_(std::move(o.header_)), record_length_(o.record_length_), data_offset_(o.data_offset_), at_(o.at_),
      laszip_(std::move(o.laszip_)), entries_(std::move(o.entries_)), keys_(std::move(o.keys_)), points_(o.points_),
      lo_(o.lo_), hi_(o.hi_), by_return_(o.by_return_), gps_min_(o.gps_min_), gps_max_(o.gps_max_), depth_(o.depth_),
      largest_(o.largest_) {}

CopcStreamWriter::~CopcStreamWriter() {
  if (file_) {
    std::fclose(file_);
    std::remove(tmp_.c_str());
  }
}

Status CopcStreamWriter::fail(const std::string& message) {
  failed_ = true;
  if (file_) {
    std::fclose(file_);
    file_ = nullptr;
    std::remove(tmp_.c_str());
  }
  return Status::error(message);
}

Status CopcStreamWriter::add_node(const CopcKey& key, std::span<const char> records) {
  const CopcNodeRecords one{key, records};
  return add_nodes(std::span<const CopcNodeRecords>(&one, 1));
}

Status CopcStreamWriter::add_nodes(std::span<const CopcNodeRecords> nodes) {
  if (failed_ || !file_) return Status::error(path_ + ": the COPC writer has failed or finished; nothing more is added");
  const std::size_t R = record_length_;
  // The keys, in order: inside the cube, new, their parent added (before, or earlier in this call).
  for (const CopcNodeRecords& n : nodes) {
    const CopcKey& k = n.key;
    const std::string where = path_ + ": node " + key_name(k) + ": ";
    if (k.level < 0 || k.level > kCopcMaxLevel)
      return fail(where + "level " + std::to_string(k.level) + " (0 to " + std::to_string(kCopcMaxLevel) + ")");
    const std::int64_t cells = std::int64_t(1) << k.level;
    if (k.x < 0 || k.y < 0 || k.z < 0 || k.x >= cells || k.y >= cells || k.z >= cells)
      return fail(where + "outside the cube (x, y, z from 0 to " + std::to_string(cells - 1) + " at level " +
                  std::to_string(k.level) + ")");
    if (k.level > 0 && !keys_.contains(CopcKey{k.level - 1, k.x / 2, k.y / 2, k.z / 2}))
      return fail(where + "its parent " + key_name(CopcKey{k.level - 1, k.x / 2, k.y / 2, k.z / 2}) +
                  " was not added before it (a COPC reader walks from the root)");
    if (!keys_.insert(k).second) return fail(where + "added twice");
    if (n.records.empty() || n.records.size() % R != 0)
      return fail(where + std::to_string(n.records.size()) + " bytes are not whole records of " + std::to_string(R) +
                  " (point format " + std::to_string(header_.format) + "; at least one)");
    if (n.records.size() / R > std::uint64_t(std::numeric_limits<std::int32_t>::max()))
      return fail(where + std::to_string(n.records.size() / R) + " points, more than a COPC entry holds (2^31 - 1)");
  }
  // Each node: its points inside its cube, what it adds to the header, its chunk.
  std::vector<NodeFacts> facts(nodes.size());
  std::vector<std::vector<std::uint8_t>> coded(nodes.size());
  std::vector<std::string> errors(nodes.size());
  const Quantization& q = header_.quantization;
  tbb::parallel_for(std::size_t(0), nodes.size(), [&](std::size_t i) {
    const CopcKey& k = nodes[i].key;
    const char* rec = nodes[i].records.data();
    const std::size_t count = nodes[i].records.size() / R;
    const double edge = 2.0 * header_.halfsize / double(std::int64_t(1) << k.level);
    const std::int32_t index[3] = {k.x, k.y, k.z};
    double lo[3], hi[3];
    for (std::size_t a = 0; a < 3; ++a) {
      lo[a] = header_.center[a] - header_.halfsize + edge * index[a] - 0.5 * q.scale[a];
      hi[a] = lo[a] + edge + q.scale[a];
    }
    NodeFacts& f = facts[i];
    f.lo.fill(std::numeric_limits<std::int64_t>::max());
    f.hi.fill(std::numeric_limits<std::int64_t>::min());
    f.gps_min = std::numeric_limits<double>::infinity(), f.gps_max = -f.gps_min;
    for (std::size_t p = 0; p < count; ++p) {
      const char* r = rec + p * R;
      for (std::size_t a = 0; a < 3; ++a) {
        const std::int32_t v = load<std::int32_t>(r + 4 * a);
        const double c = double(v) * q.scale[a] + q.offset[a];
        if (!(c >= lo[a] && c <= hi[a])) {
          errors[i] = path_ + ": node " + key_name(k) + ": point " + std::to_string(p) + "'s " + "xyz"[a] + " " +
                      std::to_string(c) + " is outside the node's cube [" + std::to_string(lo[a] + 0.5 * q.scale[a]) + ", " +
                      std::to_string(hi[a] - 0.5 * q.scale[a]) + "]";
          return;
        }
        f.lo[a] = std::min<std::int64_t>(f.lo[a], v), f.hi[a] = std::max<std::int64_t>(f.hi[a], v);
      }
      const unsigned ret = unsigned(std::uint8_t(r[14]) & 15);
      if (ret >= 1) ++f.by_return[ret - 1];
      const double t = load<double>(r + kGpsAt);
      f.gps_min = std::min(f.gps_min, t), f.gps_max = std::max(f.gps_max, t);
    }
    StatusOr<std::vector<std::uint8_t>> c = encode_laz_chunk(nodes[i].records, header_.format, R);
    if (!c.ok()) errors[i] = path_ + ": node " + key_name(k) + ": " + c.status().message();
    else if (c.value().size() > std::uint64_t(std::numeric_limits<std::int32_t>::max()))
      errors[i] = path_ + ": node " + key_name(k) + ": " + std::to_string(c.value().size()) +
                  " bytes, more than a COPC entry holds (2^31 - 1)";
    else coded[i] = std::move(c.value());
  });
  for (const std::string& e : errors)
    if (!e.empty()) return fail(e);
  // Appended in order; the header's facts gathered.
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    const std::uint64_t count = nodes[i].records.size() / R;
    std::fwrite(coded[i].data(), 1, coded[i].size(), file_);
    entries_.push_back({nodes[i].key, at_, std::uint32_t(coded[i].size()), std::uint32_t(count)});
    at_ += coded[i].size();
    std::vector<std::uint8_t>().swap(coded[i]);
    const NodeFacts& f = facts[i];
    for (std::size_t a = 0; a < 3; ++a) {
      lo_[a] = points_ ? std::min(lo_[a], f.lo[a]) : f.lo[a];
      hi_[a] = points_ ? std::max(hi_[a], f.hi[a]) : f.hi[a];
    }
    gps_min_ = points_ ? std::min(gps_min_, f.gps_min) : f.gps_min;
    gps_max_ = points_ ? std::max(gps_max_, f.gps_max) : f.gps_max;
    for (std::size_t r = 0; r < 15; ++r) by_return_[r] += f.by_return[r];
    points_ += count;
    depth_ = std::max(depth_, nodes[i].key.level);
    largest_ = std::max(largest_, count);
  }
  if (std::ferror(file_)) return fail(path_ + ": write failed (disk full?)");
  return ok_status();
}

StatusOr<CopcWritePlan> CopcStreamWriter::finish() {
  if (failed_ || !file_) return Status::error(path_ + ": the COPC writer has failed or finished; nothing is written");
  if (entries_.empty()) return fail(path_ + ": no nodes added: a COPC file needs at least its root node 0-0-0-0");
  // The chunk table, its offset in the point data's first 8 bytes.
  std::vector<std::uint64_t> chunk_points(entries_.size()), chunk_bytes(entries_.size());
  std::vector<HierarchyEntry> entries(entries_.size());
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    const Added& a = entries_[i];
    chunk_points[i] = a.points, chunk_bytes[i] = a.bytes;
    const std::uint64_t prefix = spread(std::uint64_t(a.key.x)) | spread(std::uint64_t(a.key.y)) << 1 |
                                 spread(std::uint64_t(a.key.z)) << 2;
    entries[i] = {a.key.level, prefix, a.offset, std::int32_t(a.bytes), std::int32_t(a.points)};
  }
  const std::uint64_t table_at = at_;
  const std::vector<char> table = laz_variable_chunk_table(chunk_points, chunk_bytes);
  std::fwrite(table.data(), 1, table.size(), file_);
  const std::uint64_t evlr = table_at + table.size();
  CopcWritePlan plan;
  CopcInfo& info = plan.info;
  info.center = header_.center;
  info.halfsize = header_.halfsize;
  info.spacing = 2.0 * header_.halfsize / kCopcGridCells;
  info.gps_min = gps_min_, info.gps_max = gps_max_;
  const std::vector<char> hierarchy = hierarchy_evlr(entries, evlr, header_.page_entries, depth_, plan);
  std::fwrite(hierarchy.data(), 1, hierarchy.size(), file_);
  std::vector<char> head = stream_head(header_, record_length_, points_, lo_, hi_, by_return_, laszip_);
  patch_head(head, evlr, info);
  if (head.size() != data_offset_) return fail(path_ + ": the COPC header changed size while writing (a writer bug)");
  const std::int64_t table_offset = std::int64_t(table_at);
  if (std::fseek(file_, 0, SEEK_SET) != 0) return fail(path_ + ": cannot seek in " + tmp_ + ": " + std::strerror(errno));
  std::fwrite(head.data(), 1, head.size(), file_);
  std::fwrite(&table_offset, 1, 8, file_);
  const bool write_failed = std::ferror(file_) != 0;
  const bool close_failed = std::fclose(file_) != 0;
  file_ = nullptr;
  if (write_failed || close_failed) return fail(path_ + ": write failed (disk full?)");
  if (std::rename(tmp_.c_str(), path_.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(tmp_.c_str());
    failed_ = true;
    return Status::error(path_ + ": cannot rename into place: " + why);
  }
  plan.las.format = header_.format;
  plan.las.version_minor = 4;
  plan.las.record_length = record_length_;
  plan.las.quantization = header_.quantization;
  plan.nodes = entries_.size();
  plan.depth = depth_;
  plan.largest_node = largest_;
  failed_ = true;  // finished: nothing more
  return plan;
}

}  // namespace px
