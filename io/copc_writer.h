// COPC out (Cloud Optimized Point Cloud 1.0, copc.io): a PointCloud as a LAZ 1.4 file whose
// variable-size chunks are the nodes of an octree, listed by a hierarchy, as io/copc.h reads
// it (and PDAL, QGIS, Potree 2, npm copc and laz-perf).
//
// The file: the LAS 1.4 header; the COPC info VLR (user id "copc", record 1) first, at byte
// 375; the caller's VLRs (a LAS input's CRS); the LASzip VLR (layered items v3, chunk size
// variable); the point data, one LAZ chunk a node, coarse levels first (level, then the
// key's Morton order), each node's points in the cloud's order (a scan's order: autzen_trim
// compresses 36% smaller so than in Morton order); the chunk table; and the hierarchy, pages
// of 32-byte entries (key level, x, y, z; offset; bytes; points, -1 for a pointer to a page)
// in an EVLR (user id "copc", record 1000), the file's last bytes: one page, or (more nodes
// than page_entries) a page a subtree at one level, then the root page pointing to them.
//
// The records are the LAS writer's (io/las_writer.h, las_records), in format 6 or 7 (7 with
// colour) whatever the cloud holds: the same columns kept and dropped, the same scale and
// offset rule and notes. The octree's cube is the header's bounds' (their centre, half the
// largest extent). A node of level L cuts its cube into a grid of 128^3 cells (spacing: the
// root's edge / 128, level L's that / 2^L) and keeps, of the points its ancestors left, the
// one nearest each occupied cell's centre; the others go to its eight children. A node
// whose points (those left to it) are at most leaf_points (32,768: docs/io-lod.md has the
// file sizes and speeds it was chosen by) keeps them all, as does a node of the deepest
// level, 14 (cells of 2^-21 of the cube's edge: only points that close are
// left there). So every node holds at most 128^3 points (a volume filled at that grid),
// leaf_points, or the points that coincide within the deepest cells; the writer refuses a
// node over 2^31 - 1 points or bytes (the entry's int32 fields) with a one-line error.
//
// Nodes are encoded in parallel (TBB). Memory: the cloud, its records twice (the cloud's
// order and the nodes'), 32 bytes a point while the octree is built (its sorted codes and
// their scratch), then the compressed chunks: 1.22 GB at peak for 10 M points of format 7
// (docs/io-lod.md "COPC out").
//
// CopcStreamWriter writes a file node by node instead, from records the caller makes (a
// source that yields any node's points on demand, tests/support/terrain_scan.h): each node's
// chunk is encoded (the same LAZ chunk encoder) and appended as it comes; finish writes the
// chunk table, the hierarchy (the same pages) and the header. Memory: the nodes being added
// and, per node, its entry; never the cloud.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <span>
#include <string>
#include <unordered_set>
#include <vector>

#include "core/point_cloud.h"
#include "core/status.h"
#include "io/copc.h"
#include "io/las_writer.h"

namespace px {

struct CopcWriteOptions {
  std::vector<LasVlrBytes> vlrs;      // written after the COPC info VLR, before LASzip's (las_kept_vlrs: a CRS)
  std::uint16_t global_encoding = 0;  // the header's bits as LasWriteOptions's
  std::uint32_t leaf_points = 32768;   // a node left at most this many points keeps them all (>= 1)
  // A hierarchy of more nodes than this is written as pages: one a subtree at the shallowest
  // level whose pages (and the root page, of the levels above it) hold at most this many
  // entries each; else one page (>= 1).
  std::uint32_t page_entries = 8192;
};

// What the writer chose, for the caller to tell the user.
struct CopcWritePlan {
  LasWritePlan las;       // format 6 or 7, quantization, notes (as write_las says them)
  CopcInfo info;          // the COPC info VLR as written
  std::size_t nodes = 0;  // octree nodes: LAZ chunks and hierarchy entries
  int depth = 0;          // the deepest level
  std::uint64_t largest_node = 0;  // the points of the largest node
  std::size_t pages = 0;           // hierarchy pages, the root's included
  int page_level = 0;              // the level of the subtrees with pages of their own (0: one page)
};

// The octree's grid: cells a node's edge (the spacing is the cube's edge over this), and the
// deepest level.
inline constexpr int kCopcGridCells = 128;
inline constexpr int kCopcMaxLevel = 14;

// The file's bytes, whole (name is used in error messages).
StatusOr<std::vector<char>> encode_copc(const PointCloud& cloud, const CopcWriteOptions& options, const std::string& name,
                                        CopcWritePlan* plan = nullptr);

// Writes path whole or not at all (io/file_io.h's write_file_atomic); errors name path.
Status write_copc(const std::string& path, const PointCloud& cloud, const CopcWriteOptions& options = {},
                  CopcWritePlan* plan = nullptr);

// A file made node by node: what its header says before any node comes.
struct CopcStreamHeader {
  std::array<double, 3> center{};  // the octree's cube: centre and half its edge, file coordinates
  double halfsize = 0.0;
  Quantization quantization;       // the records' scale and offset
  int format = 7;                  // point format 6, 7 or 8, records of its base length (30, 36, 38 bytes)
  std::vector<LasVlrBytes> vlrs;   // written after the COPC info VLR, before LASzip's (a CRS)
  std::uint16_t global_encoding = 0;  // the header's bits as LasWriteOptions's
  std::uint32_t page_entries = 8192;  // the hierarchy's pages, as CopcWriteOptions's
};

// A node to add: its key and its points as LAS records of the header's format, in the order
// they are to be coded (a scan's order compresses best).
struct CopcNodeRecords {
  CopcKey key;
  std::span<const char> records;
};

// Writes path.tmp-PID as nodes come and renames it over path at finish: path is whole or
// untouched. A failed call (a bad node, a write error) removes the temporary and leaves the
// writer failed, as does destroying it unfinished. Errors are one line naming path (and the
// node: "out.copc.laz: node 3-1-2-0: ...").
//
// A node is refused when its key is outside the cube (level 0 to kCopcMaxLevel, x, y, z
// below 2^level), was added before, or its parent was not (COPC's nodes are additive: a
// reader walks from the root), when it has no records or more than 2^31 - 1 points or
// bytes, or when a point lies outside its cube (beyond half a scale step). The spacing is
// COPC's rule (the edge / 128); the spacing of the points added is the caller's.
class CopcStreamWriter {
 public:
  static StatusOr<CopcStreamWriter> open(const std::string& path, const CopcStreamHeader& header);
  CopcStreamWriter(CopcStreamWriter&& other) noexcept;
  CopcStreamWriter& operator=(CopcStreamWriter&&) = delete;
  CopcStreamWriter(const CopcStreamWriter&) = delete;
  ~CopcStreamWriter();

  Status add_node(const CopcKey& key, std::span<const char> records);
  // Several nodes, checked and encoded in parallel (TBB), appended in the order given (a
  // node's parent may come before it in the same call).
  Status add_nodes(std::span<const CopcNodeRecords> nodes);
  // The chunk table, the hierarchy EVLR, the header (counts, bounds, the info VLR's root page
  // and GPS range); then the rename. At least the root node must have been added.
  StatusOr<CopcWritePlan> finish();

  std::uint64_t points() const { return points_; }   // added so far
  std::size_t nodes() const { return entries_.size(); }

 private:
  CopcStreamWriter() = default;
  Status fail(const std::string& message);  // closes and removes the temporary, returns the error
  struct Added {
    CopcKey key;
    std::uint64_t offset = 0;
    std::uint32_t bytes = 0, points = 0;
  };
  struct KeyHash {
    std::size_t operator()(const CopcKey& k) const;
  };

  std::string path_, tmp_;
  std::FILE* file_ = nullptr;
  bool failed_ = false;
  CopcStreamHeader header_;
  std::size_t record_length_ = 0;
  std::uint64_t data_offset_ = 0, at_ = 0;  // where the point data starts; the file's end
  std::vector<char> laszip_;                // the LASzip VLR
  std::vector<Added> entries_;              // in file order
  std::unordered_set<CopcKey, KeyHash> keys_;
  std::uint64_t points_ = 0;
  std::array<std::int64_t, 3> lo_{}, hi_{};
  std::array<std::uint64_t, 15> by_return_{};
  double gps_min_ = 0.0, gps_max_ = 0.0;
  int depth_ = 0;
  std::uint64_t largest_ = 0;
};

}  // namespace px
