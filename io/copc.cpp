#include "io/copc.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace px {
namespace {

constexpr std::size_t kInfoVlrAt = 375;  // the LAS 1.4 header's size: the first VLR
constexpr std::size_t kVlrHeader = 54;
constexpr std::size_t kInfoBytes = 160;
constexpr std::size_t kEntryBytes = 32;
// Levels a key may have: x, y and z (int32) must hold 2^level cubes, and a cube of 2^-30 of
// the root's edge is below any scan's resolution.
constexpr std::int32_t kMaxLevel = 30;

template <typename T>
T load(const char* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

Status error_at(const std::string& name, std::uint64_t at, const std::string& what) {
  return Status::error(name + ": byte " + std::to_string(at) + ": " + what);
}

// Whether b is a itself or in a's subtree.
bool in_subtree(const CopcKey& a, const CopcKey& b) {
  if (b.level < a.level) return false;
  const int d = b.level - a.level;
  return (b.x >> d) == a.x && (b.y >> d) == a.y && (b.z >> d) == a.z;
}

}  // namespace

std::string key_name(const CopcKey& k) {
  return std::to_string(k.level) + "-" + std::to_string(k.x) + "-" + std::to_string(k.y) + "-" + std::to_string(k.z);
}

bool is_copc(std::span<const char> b) {
  if (b.size() < kInfoVlrAt + kVlrHeader || std::memcmp(b.data(), "LASF", 4) != 0) return false;
  if (b[24] != 1 || b[25] != 4) return false;  // LAS 1.4
  const char* v = b.data() + kInfoVlrAt;
  return std::memcmp(v + 2, "copc\0", 5) == 0 && load<std::uint16_t>(v + 18) == 1;
}

std::size_t CopcReader::KeyHash::operator()(const CopcKey& k) const {
  const std::uint64_t h = (std::uint64_t(std::uint32_t(k.x)) * 0x9E3779B97F4A7C15ull) ^ (std::uint64_t(std::uint32_t(k.y)) * 0xC2B2AE3D27D4EB4Full) ^
                          (std::uint64_t(std::uint32_t(k.z)) * 0x165667B19E3779F9ull) ^ std::uint64_t(k.level);
  return std::size_t(h ^ (h >> 29));
}

namespace {

// For a remote file: what open() reads, made present first (CopcReader::open's comment). The
// values read to find the ranges are checked only against the file's size here; open_las
// and LazDecoder::open check them as for a local file.
Status fetch_for_open(std::span<const char> file, const CopcFetch& fetch) {
  const std::uint64_t size = file.size();
  auto get = [&](std::uint64_t offset, std::uint64_t bytes) -> Status {
    if (offset >= size) return ok_status();  // past the end: open's own checks say what is wrong
    const ByteRange r{offset, std::min(bytes, size - offset)};
    return fetch(std::span<const ByteRange>(&r, 1));
  };
  constexpr std::uint64_t kHeader14 = 375;  // LAS 1.4's header
  PX_RETURN_IF_ERROR(get(0, kHeader14));
  if (size < kHeader14) return ok_status();
  const std::uint64_t data_offset = load<std::uint32_t>(file.data() + 96);
  PX_RETURN_IF_ERROR(get(0, data_offset + 8));  // the VLRs and the chunk table's offset
  if (data_offset + 8 > size) return ok_status();
  std::int64_t table = load<std::int64_t>(file.data() + data_offset);
  if (table == -1 && size >= 8) {  // written at the file's end, its last 8 bytes
    PX_RETURN_IF_ERROR(get(size - 8, 8));
    table = load<std::int64_t>(file.data() + size - 8);
  }
  if (table > 0 && std::uint64_t(table) + 8 <= size) {
    PX_RETURN_IF_ERROR(get(std::uint64_t(table), 8));
    // Its entries, arithmetic-coded: two integers a chunk, never over 16 bytes together.
    const std::uint64_t chunks = load<std::uint32_t>(file.data() + table + 4);
    PX_RETURN_IF_ERROR(get(std::uint64_t(table), 8 + 16 * chunks + 64));
  }
  std::uint64_t at = load<std::uint64_t>(file.data() + 235);  // the EVLRs
  const std::uint32_t evlrs = load<std::uint32_t>(file.data() + 243);
  constexpr std::uint64_t kEvlrHeader = 60, kSmallEvlr = 64 * 1024;
  for (std::uint32_t i = 0; i < evlrs && at + kEvlrHeader <= size; ++i) {
    PX_RETURN_IF_ERROR(get(at, kEvlrHeader));
    const std::uint64_t bytes = load<std::uint64_t>(file.data() + at + 20);
    if (bytes <= kSmallEvlr) PX_RETURN_IF_ERROR(get(at + kEvlrHeader, bytes));
    if (bytes > size - at - kEvlrHeader) break;
    at += kEvlrHeader + bytes;
  }
  return ok_status();
}

}  // namespace

StatusOr<CopcReader> CopcReader::open(std::span<const char> file, const std::string& name, CopcFetch fetch) {
  if (fetch) PX_RETURN_IF_ERROR(fetch_for_open(file, fetch));
  PX_ASSIGN_OR_RETURN(LasFile las, open_las(file, name));
  if (!is_copc(file))
    return error_at(name, kInfoVlrAt, "not a COPC file: its first VLR is not the COPC info VLR (user id \"copc\", record 1)");
  const LasVlr* vlr = nullptr;
  for (const LasVlr& v : las.info.vlrs)
    if (!v.extended && v.data_offset == kInfoVlrAt + kVlrHeader) vlr = &v;
  if (!vlr || vlr->data_bytes < kInfoBytes)
    return error_at(name, kInfoVlrAt + 20, "the COPC info VLR has " + std::to_string(vlr ? vlr->data_bytes : 0) +
                                               " bytes, not " + std::to_string(kInfoBytes));
  if (!las.info.compressed || las.info.format < 6 || las.info.format > 8)
    return error_at(name, 104, "COPC holds LAZ points of format 6, 7 or 8, not " + std::string(las.info.compressed ? "" : "uncompressed ") +
                                   "point format " + std::to_string(las.info.format));
  CopcReader r;
  r.file_ = file;
  r.name_ = name;
  r.fetch_ = std::move(fetch);
  const char* p = file.data() + vlr->data_offset;
  CopcInfo& info = r.info_;
  for (int k = 0; k < 3; ++k) info.center[std::size_t(k)] = load<double>(p + 8 * k);
  info.halfsize = load<double>(p + 24);
  info.spacing = load<double>(p + 32);
  info.root_offset = load<std::uint64_t>(p + 40);
  info.root_bytes = load<std::uint64_t>(p + 48);
  info.gps_min = load<double>(p + 56);
  info.gps_max = load<double>(p + 64);
  const std::uint64_t at = vlr->data_offset;
  for (int k = 0; k < 3; ++k)
    if (!std::isfinite(info.center[std::size_t(k)])) return error_at(name, at + 8 * std::size_t(k), "the COPC cube's centre is not finite");
  if (!std::isfinite(info.halfsize) || !(info.halfsize > 0)) return error_at(name, at + 24, "the COPC cube's half size is not a positive number");
  if (!std::isfinite(info.spacing) || !(info.spacing > 0)) return error_at(name, at + 32, "the COPC spacing is not a positive number");
  PX_ASSIGN_OR_RETURN(r.laz_, LazDecoder::open(file, las.facts, name));
  r.header_ = std::move(las.info);
  r.header_.laz_compressor = r.laz_.compressor();
  r.header_.laz_chunks = r.laz_.chunks().size();
  PX_RETURN_IF_ERROR(r.read_page(CopcKey{}, info.root_offset, info.root_bytes, at + 40));
  return r;
}

double CopcReader::spacing(int level) const { return std::ldexp(info_.spacing, -level); }

std::pair<std::array<double, 3>, std::array<double, 3>> CopcReader::cube(const CopcKey& key) const {
  const double edge = std::ldexp(2.0 * info_.halfsize, -key.level);
  const std::int32_t xyz[3] = {key.x, key.y, key.z};
  std::array<double, 3> lo{}, hi{};
  for (std::size_t k = 0; k < 3; ++k) {
    lo[k] = info_.center[k] - info_.halfsize + edge * double(xyz[k]);
    hi[k] = lo[k] + edge;
  }
  return {lo, hi};
}

Status CopcReader::read_page(const CopcKey& root, std::uint64_t offset, std::uint64_t bytes, std::uint64_t entry_at) {
  const std::string what = "the hierarchy page of " + key_name(root) + " (" + std::to_string(bytes) + " bytes at byte " +
                           std::to_string(offset) + ")";
  if (offset > file_.size() || bytes > file_.size() - offset)
    return error_at(name_, entry_at, what + " lies outside the file (" + std::to_string(file_.size()) + " bytes; truncated?)");
  if (bytes % kEntryBytes != 0)
    return error_at(name_, entry_at, what + " is not a whole number of " + std::to_string(kEntryBytes) + "-byte entries");
  if (offset < kInfoVlrAt) return error_at(name_, entry_at, what + " lies inside the LAS header");
  if (fetch_) {
    const ByteRange page{offset, bytes};
    PX_RETURN_IF_ERROR(fetch_(std::span<const ByteRange>(&page, 1)));
  }
  // Pages never overlap (so a cycle of pages, which reaches one twice, is refused, and the
  // entries read are bounded by the file's bytes).
  if (auto next = pages_.upper_bound(offset); bytes > 0) {
    if (next != pages_.end() && next->first < offset + bytes)
      return error_at(name_, entry_at, what + " overlaps the page at byte " + std::to_string(next->first));
    if (next != pages_.begin() && std::prev(next)->second > offset) {
      const std::uint64_t other = std::prev(next)->first;
      return error_at(name_, entry_at,
                      what + (other == offset ? " is reached twice (a cycle of pages)" : " overlaps the page at byte " + std::to_string(other)));
    }
  }
  pages_[offset] = offset + bytes;
  for (std::uint64_t e = offset; e < offset + bytes; e += kEntryBytes) {
    const char* p = file_.data() + e;
    const CopcKey k{load<std::int32_t>(p), load<std::int32_t>(p + 4), load<std::int32_t>(p + 8), load<std::int32_t>(p + 12)};
    Entry entry{load<std::uint64_t>(p + 16), load<std::int32_t>(p + 24), load<std::int32_t>(p + 28), e};
    if (k.level < 0 || k.level > kMaxLevel)
      return error_at(name_, e, "hierarchy entry of level " + std::to_string(k.level) + " (0 to " + std::to_string(kMaxLevel) + ")");
    const std::int64_t cubes = std::int64_t(1) << k.level;
    if (k.x < 0 || k.y < 0 || k.z < 0 || k.x >= cubes || k.y >= cubes || k.z >= cubes)
      return error_at(name_, e, "hierarchy key " + key_name(k) + " lies outside level " + std::to_string(k.level) + "'s " +
                                    std::to_string(cubes) + " cubes an axis");
    if (!in_subtree(root, k))
      return error_at(name_, e, "hierarchy key " + key_name(k) + " is not in the subtree of " + key_name(root) + ", whose page lists it");
    if (entry.points < -1) return error_at(name_, e + 28, "node " + key_name(k) + " has " + std::to_string(entry.points) + " points");
    if (entry.bytes < 0) return error_at(name_, e + 24, "node " + key_name(k) + " has " + std::to_string(entry.bytes) + " bytes");
    // (a pointer's own entry was taken out before its page is read: its page may list the key)
    if (auto [it, fresh] = entries_.try_emplace(k, entry); !fresh)
      return error_at(name_, e, "hierarchy key " + key_name(k) + " is listed twice (also at byte " + std::to_string(it->second.at) + ")");
    deepest_ = std::max(deepest_, std::size_t(k.level));
  }
  return ok_status();
}

StatusOr<const CopcReader::Entry*> CopcReader::entry(const CopcKey& k) {
  for (;;) {
    auto it = entries_.find(k);
    if (it == entries_.end()) return static_cast<const Entry*>(nullptr);
    if (it->second.points != -1) return &it->second;
    const Entry pointer = it->second;
    entries_.erase(it);  // the page lists the key's own entry, if it has one
    PX_RETURN_IF_ERROR(read_page(k, pointer.offset, std::uint64_t(pointer.bytes), pointer.at));
    // (a page listing k's pointer again, to itself, is refused by read_page: reached twice)
  }
}

bool CopcReader::has_children(const CopcKey& k) const {
  if (k.level >= kMaxLevel) return false;
  for (int i = 0; i < 8; ++i)
    if (entries_.count({k.level + 1, 2 * k.x + (i & 1), 2 * k.y + ((i >> 1) & 1), 2 * k.z + ((i >> 2) & 1)})) return true;
  return false;
}

std::uint32_t CopcReader::points(const CopcKey& k) const {
  const auto it = entries_.find(k);
  return it == entries_.end() || it->second.points < 0 ? 0 : std::uint32_t(it->second.points);
}

StatusOr<CopcNode> CopcReader::node_of(const CopcKey& k, const Entry& e) const {
  CopcNode n{k, e.offset, std::uint32_t(e.bytes), std::uint32_t(e.points), e.at};
  const std::string what = "node " + key_name(k) + " (" + std::to_string(n.points) + " points in " + std::to_string(n.bytes) +
                           " bytes at byte " + std::to_string(n.offset) + ")";
  if (n.offset > file_.size() || n.bytes > file_.size() - n.offset)
    return error_at(name_, e.at, what + " lies outside the file (" + std::to_string(file_.size()) + " bytes; truncated?)");
  // The chunk table lists every node's chunk: the node must be one of them.
  const std::vector<LazChunk>& chunks = laz_.chunks();
  auto c = std::lower_bound(chunks.begin(), chunks.end(), n.offset, [](const LazChunk& a, std::uint64_t o) { return a.offset < o; });
  if (c == chunks.end() || c->offset != n.offset)
    return error_at(name_, e.at, what + " does not start a chunk of the LAZ chunk table");
  if (c->bytes != n.bytes || c->points != n.points)
    return error_at(name_, e.at, what + " disagrees with the chunk table's chunk there (" + std::to_string(c->points) + " points in " +
                                     std::to_string(c->bytes) + " bytes)");
  return n;
}

StatusOr<std::vector<CopcNode>> CopcReader::select(const std::function<bool(const CopcKey&)>& want) {
  std::vector<CopcNode> out;
  std::vector<CopcKey> stack{CopcKey{}};
  while (!stack.empty()) {
    const CopcKey k = stack.back();
    stack.pop_back();
    PX_ASSIGN_OR_RETURN(const Entry* e, entry(k));
    if (!e) continue;  // a pointer to a page that does not list its key: nothing of its own
    if (e->points > 0) {
      PX_ASSIGN_OR_RETURN(CopcNode n, node_of(k, *e));
      out.push_back(n);
    }
    if (k.level >= kMaxLevel) continue;
    for (int i = 7; i >= 0; --i) {  // popped in x, y, z order
      const CopcKey c{k.level + 1, 2 * k.x + (i & 1), 2 * k.y + ((i >> 1) & 1), 2 * k.z + ((i >> 2) & 1)};
      if (entries_.count(c) && want(c)) stack.push_back(c);  // (k's page lists c, or its page's pointer)
    }
  }
  return out;
}

StatusOr<std::vector<CopcNode>> CopcReader::nodes() {
  // Every page read first (a key whose ancestors are missing is still a node of the file).
  for (bool pointers = true; pointers;) {
    pointers = false;
    std::vector<CopcKey> todo;
    for (const auto& [k, e] : entries_)
      if (e.points == -1) todo.push_back(k);
    for (const CopcKey& k : todo) {
      PX_ASSIGN_OR_RETURN(const Entry* resolved, entry(k));
      static_cast<void>(resolved);
      pointers = true;
    }
  }
  std::vector<CopcNode> out;
  std::uint64_t points = 0;
  for (const auto& [k, e] : entries_) {
    if (e.points <= 0) continue;
    PX_ASSIGN_OR_RETURN(CopcNode n, node_of(k, e));
    out.push_back(n);
    points += n.points;
  }
  std::sort(out.begin(), out.end(), [](const CopcNode& a, const CopcNode& b) { return a.offset < b.offset; });
  for (std::size_t i = 1; i < out.size(); ++i)
    if (out[i].offset == out[i - 1].offset)
      return error_at(name_, out[i].entry_at, "node " + key_name(out[i].key) + " is the chunk of node " + key_name(out[i - 1].key) +
                                                  " too (byte " + std::to_string(out[i].offset) + ")");
  if (points != header_.count)
    return error_at(name_, info_.root_offset, "the hierarchy's nodes hold " + std::to_string(points) + " points, the header says " +
                                                  std::to_string(header_.count));
  return out;
}

StatusOr<PointCloud> CopcReader::read(std::span<const CopcNode> nodes, const std::array<double, 3>* origin) const {
  std::vector<LazChunk> chunks(nodes.size());
  for (std::size_t i = 0; i < nodes.size(); ++i) chunks[i] = nodes[i].chunk();
  if (fetch_) {  // every node's chunk in one go (the fetch merges neighbours and runs transfers side by side)
    std::vector<ByteRange> ranges(nodes.size());
    for (std::size_t i = 0; i < nodes.size(); ++i) ranges[i] = {nodes[i].offset, nodes[i].bytes};
    PX_RETURN_IF_ERROR(fetch_(ranges));
  }
  return decode_laz_chunks(header_, laz_, chunks, origin);
}

}  // namespace px
