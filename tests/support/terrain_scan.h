// A synthetic airborne LiDAR scan that yields any COPC node's points on demand, so that a
// file of a billion points is written node by node (io/copc_writer.h CopcStreamWriter)
// without a pass over all of them: the benchmark's 1 G-point file (docs/io-lod.md "COPC
// out") and the streaming writer's tests.
//
// The scene (synthetic, deterministic from a seed): a square tile of rolling terrain (value
// noise, four octaves, up to 228 m of relief), a town of flat-roofed buildings on a 64 m block
// grid where a low-frequency mask says so, and woods of round-crowned trees on an 8 m grid
// where another says so. A heightfield, as an airborne scanner sees it: one surface point
// a pulse; under a crown some pulses (30%) reach the ground as the second of two returns.
// Classes: ground 2, high vegetation 5, building 6; colour and intensity by class.
//
// The octree: the tile is the cube's footprint (edge: the tile's), its z range inside the
// cube. A node of level L samples the surface inside its cube on COPC's grid (spacing: the
// edge / 128 / 2^L): one point a grid cell of its footprint, jittered inside the cell (a
// hash of the cell), kept where the surface there falls inside the node's z range. Levels
// are disjoint: a cell whose x and y indices are both even at level L > 0 lies on level L - 1's
// grid, and is that level's; so the nodes down to level L hold one point for each of level
// L's cells, (128 2^L)^2 for the tile, and depth D makes 4^D x 16,384 points (D = 8:
// 1.07 G) less those of cells whose coarser node the walk skipped (write_terrain_copc:
// a node is visited only when its parent has points).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/status.h"
#include "io/copc.h"
#include "io/copc_writer.h"

namespace px::test {

struct TerrainScanOptions {
  std::uint64_t seed = 1;
  double edge = 4096.0;  // metres: the tile and the cube's edge
  std::array<double, 3> corner = {500000.0, 4000000.0, -100.0};  // the cube's lowest corner (UTM-like eastings, northings)
};

class TerrainScan {
 public:
  explicit TerrainScan(const TerrainScanOptions& options);

  // The stream writer's header: format 7, millimetre scale, the cube's corner as offset.
  CopcStreamHeader header() const;
  // Node key's points, LAS format 7 records in scan order (rows, alternating direction), appended to out.
  void node_records(const CopcKey& key, std::vector<char>& out) const;
  // The eight children of parent (in x, y, z order: child i has x += i & 1, y += (i >> 1) & 1,
  // z += i >> 2), each as node_records makes it, from one pass over their footprint's cells.
  void children_records(const CopcKey& parent, std::array<std::vector<char>, 8>& out) const;

  // The surface at (x, y), file coordinates: its height and class.
  double height(double x, double y, int* classification = nullptr) const;

 private:
  // The points of level `level`'s nodes with x, y in [x, x + c), [y, y + c) and z in
  // [z0, z0 + nz) (c: 1 when nz is 1, else 2), each node's into out[dx + c dy + c^2 dz].
  void sample(int level, std::int32_t x, std::int32_t y, std::int32_t z0, int nz, std::vector<char>* const* out) const;
  double ground(double x, double y) const;
  double noise(double x, double y, double cell, std::uint64_t salt) const;

  TerrainScanOptions o_;
};

// What write_terrain_copc wrote.
struct TerrainWrite {
  std::vector<CopcKey> keys;  // every node added, in file order
  std::uint64_t points = 0;
  CopcWritePlan plan;
};

// Writes the scan down to level depth as COPC at path (CopcStreamWriter): the root, then level
// by level the children of the nodes with points (batches of parents made on TBB's threads,
// encoded in parallel). keep_keys: record every key (a test's; the benchmark's 1 G points
// have 90 k). progress: called after each level (level, nodes, points so far).
StatusOr<TerrainWrite> write_terrain_copc(const TerrainScan& scan, const std::string& path, int depth,
                                          std::uint32_t page_entries = 8192, bool keep_keys = true,
                                          const std::function<void(int, std::size_t, std::uint64_t)>& progress = {});

}  // namespace px::test
