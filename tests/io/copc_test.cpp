// CopcReader (io/copc.h) on the COPC files of ../shared/data/laz (MANIFEST.tsv): every node
// through the hierarchy gives the points the LAZ reader reads from the same file and the
// records whose sha256 the laz-perf oracle recorded; a hierarchy rewritten into several
// pages (the root page last) lists the same nodes, and a walk reads only the pages it
// reaches; then the hierarchy's errors, each one line naming the file and a byte offset.
#include "io/copc.h"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support/fixtures.h"
#include "support/manifest.h"

#include "io/cloud_io.h"
#include "io/las.h"
#include "support/sha256.h"

namespace px {
namespace {

const std::string kData = PX_LAZ_DATA_DIR;
const std::string kColor = "PDAL/test/data/copc/1.2-with-color.copc.laz";  // 65 nodes, levels 0-3, one page

std::vector<char> read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The COPC files the manifest lists, with their node count and the oracle's sha256.
struct CopcRow {
  std::string path, sha256;
  std::size_t nodes = 0;
};
std::vector<CopcRow> copc_rows() {
  std::vector<CopcRow> rows;
  for (auto& row : test::laz_manifest(kData))
    if (row["copc"] == "True") rows.push_back({row["path"], row["oracle_sha256_points"], std::size_t(std::stoul(row["copc_nodes"]))});
  return rows;
}

// An error that starts with `start` ("c.laz", or "c.laz: byte 31604") and names a byte offset.
void expect_one_line_error(const Status& s, const std::string& start, const std::string& what) {
  ASSERT_FALSE(s.ok());
  const std::string& m = s.message();
  EXPECT_EQ(m.rfind(start, 0), 0u) << m;
  EXPECT_EQ(m.find(": byte "), start.find(": ") == std::string::npos ? start.size() : start.find(": ")) << m;
  EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  EXPECT_NE(m.find(what), std::string::npos) << m;
}

// Opens the file and lists every node: the first error on the way.
Status open_and_list(const std::vector<char>& file, const std::string& name) {
  PX_ASSIGN_OR_RETURN(CopcReader r, CopcReader::open(file, name));
  PX_ASSIGN_OR_RETURN(const std::vector<CopcNode> nodes, r.nodes());
  PX_ASSIGN_OR_RETURN(const PointCloud c, r.read(nodes));
  static_cast<void>(c);
  return ok_status();
}

template <typename T>
T get(const std::vector<char>& b, std::size_t at) {
  T v;
  std::memcpy(&v, b.data() + at, sizeof v);
  return v;
}
template <typename T>
void put(std::vector<char>& b, std::size_t at, T v) {
  std::memcpy(b.data() + at, &v, sizeof v);
}

constexpr std::size_t kInfo = 375 + 54;  // the COPC info VLR's payload

struct RawEntry {
  CopcKey key;
  std::uint64_t offset = 0;
  std::int32_t bytes = 0, points = 0;
};

// The root page's entries (a single-page hierarchy: every entry in it).
std::vector<RawEntry> root_entries(const std::vector<char>& file) {
  const auto at = get<std::uint64_t>(file, kInfo + 40), bytes = get<std::uint64_t>(file, kInfo + 48);
  std::vector<RawEntry> out;
  for (std::uint64_t e = at; e < at + bytes; e += 32)
    out.push_back({{get<std::int32_t>(file, e), get<std::int32_t>(file, e + 4), get<std::int32_t>(file, e + 8), get<std::int32_t>(file, e + 12)},
                   get<std::uint64_t>(file, e + 16), get<std::int32_t>(file, e + 24), get<std::int32_t>(file, e + 28)});
  return out;
}

bool under(const CopcKey& a, const CopcKey& b) {  // b in a's subtree
  const int d = b.level - a.level;
  return d >= 0 && (b.x >> d) == a.x && (b.y >> d) == a.y && (b.z >> d) == a.z;
}

// A file whose single hierarchy page (the last EVLR: the file's last bytes) is rewritten as
// a page per key of page_roots (each entry in the page of its deepest page root above or at
// it, each page root's pointer in its parent's page), written children first, the root page
// last, where the old page was (the EVLR's length updated).
std::vector<char> with_pages(const std::vector<char>& file, const std::vector<CopcKey>& page_roots) {
  const std::vector<RawEntry> entries = root_entries(file);
  const auto old_at = get<std::uint64_t>(file, kInfo + 40);
  std::vector<char> out(file.begin(), file.begin() + std::ptrdiff_t(old_at));
  std::vector<CopcKey> roots = page_roots;
  std::sort(roots.begin(), roots.end(), [](const CopcKey& a, const CopcKey& b) { return a.level > b.level; });
  auto owner = [&](const CopcKey& k, bool strict) {  // the deepest page root above k (or at it)
    const CopcKey* best = nullptr;
    for (const CopcKey& r : roots)
      if (under(r, k) && !(strict && r == k) && (!best || r.level > best->level)) best = &r;
    return best;
  };
  std::map<std::string, std::pair<std::uint64_t, std::int32_t>> written;  // page root -> where
  auto write_page = [&](const CopcKey* root) {
    const std::uint64_t at = out.size();
    auto add = [&](const CopcKey& k, std::uint64_t offset, std::int32_t bytes, std::int32_t points) {
      const std::size_t e = out.size();
      out.resize(e + 32);
      put(out, e, k.level), put(out, e + 4, k.x), put(out, e + 8, k.y), put(out, e + 12, k.z);
      put(out, e + 16, offset), put(out, e + 24, bytes), put(out, e + 28, points);
    };
    for (const RawEntry& e : entries)
      if (owner(e.key, false) == root) add(e.key, e.offset, e.bytes, e.points);
    for (const CopcKey& r : roots)
      if (owner(r, true) == root) {
        const auto [o, b] = written.at(key_name(r));
        add(r, o, b, -1);
      }
    return std::make_pair(at, std::int32_t(out.size() - at));
  };
  for (const CopcKey& r : roots) written[key_name(r)] = write_page(&r);
  const auto [root_at, root_bytes] = write_page(nullptr);
  put<std::uint64_t>(out, kInfo + 40, root_at);
  put<std::uint64_t>(out, kInfo + 48, std::uint64_t(root_bytes));
  put<std::uint64_t>(out, old_at - 60 + 20, out.size() - old_at);  // the hierarchy EVLR's length
  return out;
}

// The keys of levels 1 and 2 that have entries: the 65-node file's hierarchy in 1 + 8 + ... pages.
std::vector<CopcKey> levels_one_and_two(const std::vector<char>& file) {
  std::vector<CopcKey> keys;
  for (const RawEntry& e : root_entries(file))
    if (e.key.level == 1 || e.key.level == 2) keys.push_back(e.key);
  return keys;
}

std::vector<char> records_of(const CopcReader& r, const std::vector<CopcNode>& nodes) {
  std::vector<char> records;
  const std::size_t R = r.header().record_length;
  for (const CopcNode& n : nodes) {
    std::vector<char> one(std::size_t(n.points) * R);
    EXPECT_TRUE(r.decoder().decode(n.chunk(), one).ok());
    records.insert(records.end(), one.begin(), one.end());
  }
  return records;
}

TEST(CopcRead, EveryFileThroughItsHierarchyIsTheLazReadersPointsAndTheOraclesRecords) {
  const std::vector<CopcRow> rows = copc_rows();
  ASSERT_EQ(rows.size(), 4u) << kData << "/MANIFEST.tsv: the COPC files of 1, 1, 5 and 65 nodes";
  for (const CopcRow& row : rows) {
    SCOPED_TRACE(row.path);
    const std::vector<char> file = read_file(kData + "/" + row.path);
    ASSERT_TRUE(is_copc(file));
    StatusOr<CopcReader> r = CopcReader::open(file, row.path);
    ASSERT_TRUE(r.ok()) << r.status().message();
    EXPECT_EQ(r.value().pages_read(), 1u);
    StatusOr<std::vector<CopcNode>> nodes = r.value().nodes();
    ASSERT_TRUE(nodes.ok()) << nodes.status().message();
    EXPECT_EQ(nodes.value().size(), row.nodes);
    StatusOr<PointCloud> copc = r.value().read(nodes.value());
    StatusOr<PointCloud> laz = parse_las(file, row.path);
    ASSERT_TRUE(copc.ok() && laz.ok());
    test::expect_same_lidar_cloud(copc.value(), laz.value());
    test::Sha256 sha;
    const std::vector<char> records = records_of(r.value(), nodes.value());
    sha.add(records.data(), records.size());
    EXPECT_EQ(sha.hex(), row.sha256);
    // read_cloud takes the hierarchy's path for a COPC file.
    StatusOr<LoadedCloud> loaded = read_cloud(kData + "/" + row.path);
    ASSERT_TRUE(loaded.ok()) << loaded.status().message();
    test::expect_same_lidar_cloud(loaded.value().cloud, laz.value());
  }
}

TEST(CopcRead, TheInfoVlrAndTheKeysCubes) {
  const std::vector<char> file = read_file(kData + "/" + kColor);
  StatusOr<CopcReader> r = CopcReader::open(file, kColor);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const CopcInfo& i = r.value().info();
  EXPECT_DOUBLE_EQ(i.halfsize, 2317.8649999999907);
  EXPECT_DOUBLE_EQ(i.spacing, 2.0 * i.halfsize / 128);  // untwine's: 128 cells an edge at the root
  EXPECT_EQ(i.root_offset, 31604u);
  EXPECT_EQ(i.root_bytes, 65u * 32);
  EXPECT_DOUBLE_EQ(r.value().spacing(3), i.spacing / 8);
  const auto [lo, hi] = r.value().cube({1, 1, 0, 1});
  EXPECT_DOUBLE_EQ(lo[0], i.center[0]);
  EXPECT_DOUBLE_EQ(hi[1], i.center[1]);
  EXPECT_DOUBLE_EQ(hi[2], i.center[2] + i.halfsize);
  StatusOr<std::vector<CopcNode>> nodes = r.value().nodes();
  ASSERT_TRUE(nodes.ok());
  EXPECT_EQ(r.value().deepest_level(), 3u);
  // Every point lies in its node's cube.
  for (const CopcNode& n : nodes.value()) {
    StatusOr<PointCloud> c = r.value().read(std::span<const CopcNode>(&n, 1));
    ASSERT_TRUE(c.ok());
    const auto [a, b] = r.value().cube(n.key);
    for (std::size_t p = 0; p < c.value().size(); ++p) {
      const double x = c.value().origin[0] + c.value().x[p], z = c.value().origin[2] + c.value().z[p];
      EXPECT_TRUE(x >= a[0] - 0.01 && x <= b[0] + 0.01 && z >= a[2] - 0.01 && z <= b[2] + 0.01) << key_name(n.key);
    }
  }
}

TEST(CopcRead, AHierarchyOfSeveralPagesRootLastListsTheSameNodes) {
  const std::vector<char> file = read_file(kData + "/" + kColor);
  const std::vector<char> paged = with_pages(file, levels_one_and_two(file));
  StatusOr<CopcReader> one = CopcReader::open(file, "one.copc.laz"), many = CopcReader::open(paged, "many.copc.laz");
  ASSERT_TRUE(one.ok() && many.ok()) << many.status().message();
  EXPECT_EQ(many.value().info().root_offset + many.value().info().root_bytes, paged.size());  // the root page comes last
  EXPECT_EQ(many.value().pages_read(), 1u);                                   // only the root page so far
  StatusOr<std::vector<CopcNode>> a = one.value().nodes(), b = many.value().nodes();
  ASSERT_TRUE(a.ok() && b.ok()) << b.status().message();
  ASSERT_EQ(a.value().size(), b.value().size());
  for (std::size_t i = 0; i < a.value().size(); ++i) {
    EXPECT_EQ(a.value()[i].key, b.value()[i].key);
    EXPECT_EQ(a.value()[i].offset, b.value()[i].offset);
    EXPECT_EQ(a.value()[i].points, b.value()[i].points);
  }
  const std::size_t pages = many.value().pages_read();
  EXPECT_GT(pages, 9u);  // the root's, every level-1 key's and level-2 key's
  StatusOr<PointCloud> pa = one.value().read(a.value()), pb = many.value().read(b.value());
  ASSERT_TRUE(pa.ok() && pb.ok());
  test::expect_same_lidar_cloud(pa.value(), pb.value());
  // The LAS reader still reads it (the EVLR's new length), and read_cloud through the pages.
  StatusOr<PointCloud> las = parse_las(paged, "many.copc.laz");
  ASSERT_TRUE(las.ok()) << las.status().message();
  test::expect_same_lidar_cloud(las.value(), pa.value());
}

TEST(CopcRead, AWalkReadsOnlyThePagesItReaches) {
  const std::vector<char> file = read_file(kData + "/" + kColor);
  const std::vector<char> paged = with_pages(file, levels_one_and_two(file));
  StatusOr<CopcReader> r = CopcReader::open(paged, "many.copc.laz");
  ASSERT_TRUE(r.ok());
  // The root alone: its page only.
  StatusOr<std::vector<CopcNode>> root = r.value().select([](const CopcKey&) { return false; });
  ASSERT_TRUE(root.ok());
  ASSERT_EQ(root.value().size(), 1u);
  EXPECT_EQ(root.value()[0].key, CopcKey{});
  EXPECT_EQ(r.value().pages_read(), 1u);
  // Down to level 1: the level-1 pages, not the level-2 ones.
  StatusOr<std::vector<CopcNode>> one = r.value().select([](const CopcKey& k) { return k.level <= 1; });
  ASSERT_TRUE(one.ok());
  std::size_t level1 = 0;
  for (const RawEntry& e : root_entries(file)) level1 += e.key.level == 1;
  EXPECT_EQ(one.value().size(), 1 + level1);
  EXPECT_EQ(r.value().pages_read(), 1 + level1);
  // One octant all the way down: the same nodes as the single page's walk.
  auto octant = [](const CopcKey& k) { return k.level == 1 || under({1, 1, 0, 0}, k); };
  StatusOr<CopcReader> flat = CopcReader::open(file, "one.copc.laz");
  StatusOr<std::vector<CopcNode>> a = r.value().select(octant), b = flat.value().select(octant);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a.value().size(), b.value().size());
  for (std::size_t i = 0; i < a.value().size(); ++i) EXPECT_EQ(a.value()[i].key, b.value()[i].key);
  EXPECT_GT(a.value().size(), 2u);
}

// The entry of key k in the root page of file (a single page).
std::size_t entry_of(const std::vector<char>& file, const CopcKey& k) {
  const auto at = get<std::uint64_t>(file, kInfo + 40), bytes = get<std::uint64_t>(file, kInfo + 48);
  for (std::uint64_t e = at; e < at + bytes; e += 32)
    if (get<std::int32_t>(file, e) == k.level && get<std::int32_t>(file, e + 4) == k.x && get<std::int32_t>(file, e + 8) == k.y &&
        get<std::int32_t>(file, e + 12) == k.z)
      return std::size_t(e);
  ADD_FAILURE() << key_name(k);
  return 0;
}

TEST(CopcMalformed, NodesAndPagesOutsideTheFile) {
  const std::vector<char> file = read_file(kData + "/" + kColor);
  std::vector<char> bad = file;
  const std::size_t e = entry_of(bad, {1, 0, 0, 0});
  put<std::uint64_t>(bad, e + 16, file.size() + 10);
  expect_one_line_error(open_and_list(bad, "c.laz"), "c.laz: byte " + std::to_string(e), "lies outside the file");
  bad = file;
  put<std::uint64_t>(bad, kInfo + 40, file.size() - 64);  // the root page running past the end
  expect_one_line_error(open_and_list(bad, "c.laz"), "c.laz: byte " + std::to_string(kInfo + 40), "lies outside the file");
  bad = file;
  put<std::uint64_t>(bad, kInfo + 48, 65 * 32 - 5);
  expect_one_line_error(open_and_list(bad, "c.laz"), "c.laz", "not a whole number of 32-byte entries");
  // A page pointer outside the file.
  bad = file;
  put<std::int32_t>(bad, e + 28, -1);
  put<std::uint64_t>(bad, e + 16, file.size());
  put<std::int32_t>(bad, e + 24, 64);
  expect_one_line_error(open_and_list(bad, "c.laz"), "c.laz: byte " + std::to_string(e), "hierarchy page of 1-0-0-0");
}

TEST(CopcMalformed, ACycleOfPagesAndOverlappingPages) {
  const std::vector<char> file = read_file(kData + "/" + kColor);
  const std::vector<char> paged = with_pages(file, levels_one_and_two(file));
  const auto root_at = get<std::uint64_t>(paged, kInfo + 40), root_bytes = get<std::uint64_t>(paged, kInfo + 48);
  // The root page's first pointer (a level-1 key's page), made to point at the root page itself.
  std::size_t pointer = 0;
  for (std::uint64_t e = root_at; e < root_at + root_bytes && !pointer; e += 32)
    if (get<std::int32_t>(paged, e + 28) == -1) pointer = std::size_t(e);
  ASSERT_NE(pointer, 0u);
  std::vector<char> bad = paged;
  put<std::uint64_t>(bad, pointer + 16, root_at);
  put<std::int32_t>(bad, pointer + 24, std::int32_t(root_bytes));
  expect_one_line_error(open_and_list(bad, "c.laz"), "c.laz: byte " + std::to_string(pointer), "reached twice (a cycle of pages)");
  // A child page that points back at its parent's page is the same cycle; one that starts
  // inside another page overlaps it.
  bad = paged;
  put<std::uint64_t>(bad, pointer + 16, root_at + 32);
  put<std::int32_t>(bad, pointer + 24, 32);
  expect_one_line_error(open_and_list(bad, "c.laz"), "c.laz: byte " + std::to_string(pointer), "overlaps the page at byte");
  // A key outside the subtree of the page that lists it.
  bad = paged;
  const std::uint64_t child = get<std::uint64_t>(paged, pointer + 16);
  const CopcKey owner{get<std::int32_t>(paged, pointer), get<std::int32_t>(paged, pointer + 4), get<std::int32_t>(paged, pointer + 8),
                      get<std::int32_t>(paged, pointer + 12)};
  put<std::int32_t>(bad, child + 4, owner.x ^ 1);  // its first entry moved to the neighbouring octant
  expect_one_line_error(open_and_list(bad, "c.laz"), "c.laz: byte " + std::to_string(child), "is not in the subtree of");
}

TEST(CopcMalformed, ANodeThatDisagreesWithItsChunk) {
  const std::vector<char> file = read_file(kData + "/" + kColor);
  const std::size_t e = entry_of(file, {2, 0, 0, 0});
  std::vector<char> bad = file;
  put<std::int32_t>(bad, e + 28, get<std::int32_t>(file, e + 28) + 1);  // a point more than its chunk holds
  expect_one_line_error(open_and_list(bad, "c.laz"), "c.laz: byte " + std::to_string(e), "disagrees with the chunk table's chunk");
  bad = file;
  put<std::int32_t>(bad, e + 24, get<std::int32_t>(file, e + 24) - 10);  // bytes
  expect_one_line_error(open_and_list(bad, "c.laz"), "c.laz: byte " + std::to_string(e), "disagrees with the chunk table's chunk");
  bad = file;
  put<std::uint64_t>(bad, e + 16, get<std::uint64_t>(file, e + 16) + 4);  // inside a chunk
  expect_one_line_error(open_and_list(bad, "c.laz"), "c.laz: byte " + std::to_string(e), "does not start a chunk");
  // Two keys on one chunk (the other node's entry copied, its key kept).
  bad = file;
  const std::size_t other = entry_of(file, {1, 0, 0, 0});
  std::memcpy(bad.data() + e + 16, file.data() + other + 16, 16);
  expect_one_line_error(open_and_list(bad, "c.laz"), "c.laz", "is the chunk of node");
  // A node dropped (no points): the hierarchy holds fewer than the header's.
  bad = file;
  put<std::int32_t>(bad, e + 28, 0);
  expect_one_line_error(open_and_list(bad, "c.laz"), "c.laz", "the hierarchy's nodes hold");
  // A key listed twice, a level out of range, a negative count.
  bad = file;
  std::memcpy(bad.data() + e, bad.data() + other, 16);
  expect_one_line_error(open_and_list(bad, "c.laz"), "c.laz", "is listed twice");
  bad = file;
  put<std::int32_t>(bad, e, 31);
  expect_one_line_error(open_and_list(bad, "c.laz"), "c.laz: byte " + std::to_string(e), "level 31");
  bad = file;
  put<std::int32_t>(bad, e + 4, 4);
  expect_one_line_error(open_and_list(bad, "c.laz"), "c.laz: byte " + std::to_string(e), "lies outside level 2's 4 cubes");
  bad = file;
  put<std::int32_t>(bad, e + 28, -2);
  expect_one_line_error(open_and_list(bad, "c.laz"), "c.laz: byte " + std::to_string(e + 28), "has -2 points");
}

TEST(CopcMalformed, TheInfoVlr) {
  const std::vector<char> file = read_file(kData + "/" + kColor);
  std::vector<char> bad = file;
  put<double>(bad, kInfo + 32, 0.0);
  expect_one_line_error(open_and_list(bad, "c.laz"), "c.laz: byte " + std::to_string(kInfo + 32), "spacing");
  bad = file;
  put<double>(bad, kInfo + 24, -1.0);
  expect_one_line_error(open_and_list(bad, "c.laz"), "c.laz: byte " + std::to_string(kInfo + 24), "half size");
  bad = file;
  bad[375 + 2] = 'x';  // not COPC any more: the LAZ reader's file
  EXPECT_FALSE(is_copc(bad));
  expect_one_line_error(open_and_list(bad, "c.laz"), "c.laz: byte 375", "not a COPC file");
  EXPECT_TRUE(parse_las(bad, "c.laz").ok());
}

// Every prefix of a valid file is an error, or (when what it cut is not read: the bytes after
// the hierarchy) the same points.
TEST(CopcMalformed, EveryPrefixOfAValidFileFailsCleanly) {
  const std::vector<char> flat = read_file(kData + "/PDAL/test/data/tindex/autzen_clip_native.copc.laz");
  const std::vector<char> color = read_file(kData + "/" + kColor);
  const std::vector<char> paged = with_pages(color, levels_one_and_two(color));
  for (const std::vector<char>* full : {&flat, &paged}) {
    StatusOr<CopcReader> whole = CopcReader::open(*full, "full.laz");
    ASSERT_TRUE(whole.ok());
    for (std::size_t n = 0; n < full->size(); ++n) {
      const std::vector<char> prefix(full->begin(), full->begin() + std::ptrdiff_t(n));  // exact size for ASan
      const Status s = open_and_list(prefix, "prefix.laz");
      if (s.ok()) {
        ADD_FAILURE() << "a prefix of " << n << " of " << full->size() << " bytes read";
        continue;
      }
      ASSERT_EQ(s.message().rfind("prefix.laz: byte ", 0), 0u) << n << ": " << s.message();
      ASSERT_EQ(s.message().find('\n'), std::string::npos) << s.message();
    }
  }
}

}  // namespace
}  // namespace px
