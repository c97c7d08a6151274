// COPC (Cloud Optimized Point Cloud, copc.io 1.0): a LAZ 1.4 file of point format 6, 7 or 8
// whose chunks are the nodes of an octree, listed by a hierarchy, so that a reader takes only
// the nodes it needs.
//
// The file: the COPC info VLR (user id "copc", record 1, 160 bytes) is the first VLR, at byte
// 375 right after the LAS 1.4 header: the octree's cube (centre and half its edge, file
// coordinates), the root level's point spacing (a node of level L: spacing / 2^L), where the
// root hierarchy page is, and the GPS time range. The hierarchy (an EVLR "copc" 1000 holds
// its pages; offsets are absolute, and the root page may come last) is pages of 32-byte
// entries: a VoxelKey (int32 level, x, y, z: the cube's octant at that level, 0 <= x, y, z <
// 2^level), uint64 offset, int32 byte size, int32 point count. A point count of -1 makes the
// entry a pointer to a child page (offset and byte size of that page), which lists the
// entries of that key's subtree; 0 is a node without points. Each node with points is one
// variable-size LAZ chunk (the chunk table lists the same chunks). Nodes are additive: a
// node holds a sample of its cube's points that its ancestors do not hold, so the points
// down to a level are that level's sample; every node together is the whole file.
//
// CopcReader reads the hierarchy lazily (a page the first time a walk reaches its key) and
// decodes chosen nodes in parallel into one cloud, with the LiDAR columns the LAS reader
// fills (io/las.h decode_laz_chunks). The bytes are untrusted: a page or a node outside the
// file, pages that overlap (a cycle of pages reaches one twice), a key outside its page's
// subtree or listed twice, a node whose bytes or points disagree with the chunk table's chunk
// at its offset, nodes whose points do not add up to the header's: one-line errors naming the
// file and the byte offset of the entry or field ("scan.copc.laz: byte 31604: ...").
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <span>
#include <string>
#include <unordered_map>
#include <vector>

#include "core/point_cloud.h"
#include "core/status.h"
#include "io/http_file.h"
#include "io/las.h"
#include "io/laz.h"

namespace px {

// The COPC info VLR's fields.
struct CopcInfo {
  std::array<double, 3> center{};  // the octree cube's centre, file coordinates
  double halfsize = 0.0;           // half the cube's edge
  double spacing = 0.0;            // the root level's point spacing (level L: spacing / 2^L)
  std::uint64_t root_offset = 0, root_bytes = 0;  // the root hierarchy page
  double gps_min = 0.0, gps_max = 0.0;
};

// A node of the octree: its cube is the root's split 2^level times along each axis, the
// (x, y, z)-th of those.
struct CopcKey {
  std::int32_t level = 0, x = 0, y = 0, z = 0;
  friend bool operator==(const CopcKey&, const CopcKey&) = default;
};
std::string key_name(const CopcKey& k);  // "L-X-Y-Z", as COPC tools print keys

struct CopcNode {
  CopcKey key;
  std::uint64_t offset = 0;  // its LAZ chunk's first byte
  std::uint32_t bytes = 0;   // the chunk's compressed size
  std::uint32_t points = 0;  // at least 1 (nodes without points are not listed)
  std::uint64_t entry_at = 0;  // the hierarchy entry's byte offset (for messages)
  LazChunk chunk() const { return {offset, bytes, 0, points}; }
};

// Whether bytes look like COPC: a LAS 1.4 header whose first VLR, at byte 375, is the COPC
// info VLR ("copc", record 1). Only those bytes are looked at; open checks the rest.
bool is_copc(std::span<const char> bytes);

// Makes byte ranges of a file present before they are read (a remote file: io/http_file.h's
// HttpFile::fetch). Empty for a file whose bytes are all there.
using CopcFetch = std::function<Status(std::span<const ByteRange>)>;

class CopcReader {
 public:
  // Reads the LAS header, the COPC info VLR, the LASzip VLR and the chunk table, and the root
  // hierarchy page (the other pages wait until a walk needs them). file must outlive the
  // reader; name is used in errors. With fetch, file is a remote file's span of which only
  // what fetch made present holds bytes: open asks for the header and VLRs, the chunk table,
  // the EVLRs' headers (and those under 64 KiB whole: a CRS) and the root page; a walk asks
  // for each page it reads, read() for its nodes' chunks, all at once.
  static StatusOr<CopcReader> open(std::span<const char> file, const std::string& name, CopcFetch fetch = {});

  const CopcInfo& info() const { return info_; }
  const LasHeaderInfo& header() const { return header_; }
  const LazDecoder& decoder() const { return laz_; }
  // The point spacing of level `level`'s nodes (file units): info().spacing / 2^level.
  double spacing(int level) const;
  // A key's cube in file coordinates: min and max corner.
  std::pair<std::array<double, 3>, std::array<double, 3>> cube(const CopcKey& key) const;

  // A walk from the root: every node reached that has points is listed (in walk order,
  // depth first, children in x, y, z order); a node's children that the file has are
  // reached where want(child) says so (the root is always reached). A page is read when the
  // walk first reaches the key that points to it; pages read once stay read.
  StatusOr<std::vector<CopcNode>> select(const std::function<bool(const CopcKey&)>& want);
  // Every node, in file order (their chunks' order: what the LAZ reader reads), after reading
  // every page; their points must add up to the header's.
  StatusOr<std::vector<CopcNode>> nodes();
  // The nodes' points decoded in parallel into one cloud, the nodes' points one after the
  // other in the order given (io/las.h decode_laz_chunks): every node in file order gives
  // the cloud parse_las gives. origin: the cloud's (decode_laz_chunks), else the first point.
  StatusOr<PointCloud> read(std::span<const CopcNode> nodes, const std::array<double, 3>* origin = nullptr) const;

  // Whether key k (a node reached by a walk) has children in the file: entries or page
  // pointers, which the page that lists k's entry lists too (a child is k's page's, or the
  // root of a page pointed to from it). Const: walks may run beside it, not pages being read.
  bool has_children(const CopcKey& k) const;
  // The points of node k as its entry lists them (a node reached by a walk; 0 when none).
  std::uint32_t points(const CopcKey& k) const;

  // The hierarchy pages read so far, and the deepest level their keys reach.
  std::size_t pages_read() const { return pages_.size(); }
  std::size_t deepest_level() const { return deepest_; }

 private:
  struct Entry {
    std::uint64_t offset = 0;
    std::int32_t bytes = 0, points = 0;  // points -1: a page pointer
    std::uint64_t at = 0;                // the entry's byte offset
  };
  // Reads the page for subtree `root` at [offset, offset + bytes) (entry_at: what pointed to it).
  Status read_page(const CopcKey& root, std::uint64_t offset, std::uint64_t bytes, std::uint64_t entry_at);
  // The entry of key k (a pointer resolved: its page read), or null when the hierarchy has none.
  StatusOr<const Entry*> entry(const CopcKey& k);
  StatusOr<CopcNode> node_of(const CopcKey& k, const Entry& e) const;
  struct KeyHash {
    std::size_t operator()(const CopcKey& k) const;
  };

  std::span<const char> file_;
  std::string name_;
  CopcFetch fetch_;
  LasHeaderInfo header_;
  CopcInfo info_;
  LazDecoder laz_;
  std::unordered_map<CopcKey, Entry, KeyHash> entries_;  // the pages read so far
  std::map<std::uint64_t, std::uint64_t> pages_;         // page offset -> end, every page read
  std::size_t deepest_ = 0;
};

}  // namespace px
