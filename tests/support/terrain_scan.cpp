// The synthetic scan (terrain_scan.h): value noise for the ground, hashed blocks and trees,
// a cell's point from a hash of (seed, level, cell); and the level-by-level COPC walk.
#include "support/terrain_scan.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <tbb/parallel_for.h>

namespace px::test {
namespace {

constexpr std::size_t kRecord = 36;  // LAS point format 7
constexpr int kCells = kCopcGridCells;
constexpr double kScale = 0.001;     // millimetres
constexpr std::size_t kBatch = 16;   // parents whose children are made and added together

std::uint64_t mix(std::uint64_t v) {  // splitmix64's finalizer
  v += 0x9E3779B97F4A7C15ull;
  v = (v ^ (v >> 30)) * 0xBF58476D1CE4E5B9ull;
  v = (v ^ (v >> 27)) * 0x94D049BB133111EBull;
  return v ^ (v >> 31);
}
std::uint64_t hash(std::uint64_t seed, std::uint64_t a, std::uint64_t b, std::uint64_t c) {
  return mix(mix(mix(seed ^ a) ^ b) ^ c);
}
double unit(std::uint64_t h) { return double(h >> 11) * 0x1.0p-53; }  // [0, 1)

template <typename T>
void store(char* p, T v) {
  std::memcpy(p, &v, sizeof v);
}

}  // namespace

TerrainScan::TerrainScan(const TerrainScanOptions& options) : o_(options) {}

CopcStreamHeader TerrainScan::header() const {
  CopcStreamHeader h;
  h.halfsize = 0.5 * o_.edge;
  for (std::size_t k = 0; k < 3; ++k) {
    h.center[k] = o_.corner[k] + h.halfsize;
    h.quantization.scale[k] = kScale;
    h.quantization.offset[k] = o_.corner[k];
  }
  h.format = 7;
  return h;
}

// Value noise: a hashed value at each lattice point `cell` apart, smoothly interpolated; [0, 1).
double TerrainScan::noise(double x, double y, double cell, std::uint64_t salt) const {
  const double u = x / cell, v = y / cell;
  const double fu = std::floor(u), fv = std::floor(v);
  const auto i = std::int64_t(fu), j = std::int64_t(fv);
  double a = u - fu, b = v - fv;
  a = a * a * (3.0 - 2.0 * a), b = b * b * (3.0 - 2.0 * b);
  auto at = [&](std::int64_t p, std::int64_t q) { return unit(hash(o_.seed + salt, std::uint64_t(p), std::uint64_t(q), 17)); };
  const double top = at(i, j) + a * (at(i + 1, j) - at(i, j)), bottom = at(i, j + 1) + a * (at(i + 1, j + 1) - at(i, j + 1));
  return top + b * (bottom - top);
}

// Four octaves over the tile, heights 100 to about 330 m above the file's zero.
double TerrainScan::ground(double x, double y) const {
  const double rx = x - o_.corner[0], ry = y - o_.corner[1];
  return 100.0 + 150.0 * noise(rx, ry, 1600.0, 1) + 60.0 * noise(rx, ry, 400.0, 2) + 15.0 * noise(rx, ry, 100.0, 3) +
         3.0 * noise(rx, ry, 25.0, 4);
}

double TerrainScan::height(double x, double y, int* classification) const {
  const double rx = x - o_.corner[0], ry = y - o_.corner[1];
  const double g = ground(x, y);
  auto done = [&](double z, int c) {
    if (classification) *classification = c;
    return z;
  };
  // The town: blocks of 64 m, most with a building set back 8 to 20 m from each side.
  if (noise(rx, ry, 1500.0, 5) > 0.55) {
    const double bi = std::floor(rx / 64.0), bj = std::floor(ry / 64.0);
    const std::uint64_t h = hash(o_.seed, std::uint64_t(std::int64_t(bi)), std::uint64_t(std::int64_t(bj)), 6);
    if (unit(h) < 0.6) {
      const double x0 = bi * 64.0 + 8.0 + 12.0 * unit(mix(h ^ 1)), x1 = (bi + 1) * 64.0 - 8.0 - 12.0 * unit(mix(h ^ 2));
      const double y0 = bj * 64.0 + 8.0 + 12.0 * unit(mix(h ^ 3)), y1 = (bj + 1) * 64.0 - 8.0 - 12.0 * unit(mix(h ^ 4));
      if (rx >= x0 && rx < x1 && ry >= y0 && ry < y1)
        return done(ground(o_.corner[0] + bi * 64.0 + 32.0, o_.corner[1] + bj * 64.0 + 32.0) + 6.0 + 24.0 * unit(mix(h ^ 5)), 6);
    }
    return done(g, 2);
  }
  // Woods: a tree in most 8 m cells, its crown a dome of radius 2 to 4 m, 8 to 20 m high.
  if (noise(rx, ry, 900.0, 7) > 0.5) {
    const double ti = std::floor(rx / 8.0), tj = std::floor(ry / 8.0);
    double top = g;
    for (int dj = -1; dj <= 1; ++dj)
      for (int di = -1; di <= 1; ++di) {
        const std::uint64_t h = hash(o_.seed, std::uint64_t(std::int64_t(ti) + di), std::uint64_t(std::int64_t(tj) + dj), 8);
        if (unit(h) >= 0.7) continue;
        const double cx = (ti + di) * 8.0 + 1.0 + 6.0 * unit(mix(h ^ 1)), cy = (tj + dj) * 8.0 + 1.0 + 6.0 * unit(mix(h ^ 2));
        const double r = 2.0 + 2.0 * unit(mix(h ^ 3)), tall = 8.0 + 12.0 * unit(mix(h ^ 4));
        const double d2 = ((rx - cx) * (rx - cx) + (ry - cy) * (ry - cy)) / (r * r);
        if (d2 < 1.0) top = std::max(top, g + tall * (1.0 - 0.6 * d2));
      }
    if (top > g) return done(top, 5);
  }
  return done(g, 2);
}

void TerrainScan::sample(int level, std::int32_t x, std::int32_t y, std::int32_t z0, int nz, std::vector<char>* const* out) const {
  // ncols: 1 for a node (out[0]), 2 for a parent's children (out[dx + 2 dy + 4 dz]).
  const int ncols = nz == 1 ? 1 : 2;
  const double node_edge = o_.edge / double(std::int64_t(1) << level), cell = node_edge / kCells;
  const std::int64_t gi0 = std::int64_t(x) * kCells, gj0 = std::int64_t(y) * kCells, n = std::int64_t(ncols) * kCells;
  char rec[kRecord];
  for (std::int64_t r = 0; r < n; ++r) {
    const std::int64_t gj = gj0 + r;
    for (std::int64_t s = 0; s < n; ++s) {
      const std::int64_t gi = gi0 + ((r & 1) ? n - 1 - s : s);  // rows in alternating directions, as a scanner sweeps
      if (level > 0 && (gi & 1) == 0 && (gj & 1) == 0) continue;  // level - 1's cell
      const std::uint64_t h = hash(o_.seed, std::uint64_t(level), std::uint64_t(gi), std::uint64_t(gj));
      const double px = o_.corner[0] + (double(gi) + 0.05 + 0.9 * unit(h)) * cell;
      const double py = o_.corner[1] + (double(gj) + 0.05 + 0.9 * unit(mix(h ^ 1))) * cell;
      int cls = 2;
      double pz = height(px, py, &cls);
      int ret = 1, returns = 1;
      if (cls == 5) {
        returns = 2;
        if (unit(mix(h ^ 2)) < 0.3) pz = ground(px, py), cls = 2, ret = 2;  // through the crown to the ground
      }
      const auto X = std::int32_t(std::llround((px - o_.corner[0]) / kScale));
      const auto Y = std::int32_t(std::llround((py - o_.corner[1]) / kScale));
      const auto Z = std::int32_t(std::llround((pz - o_.corner[2]) / kScale));
      // The node, from the written integers (so that the point lies in the cube it is listed in).
      const std::int64_t dx = std::int64_t(std::floor(double(X) * kScale / node_edge)) - x;
      const std::int64_t dy = std::int64_t(std::floor(double(Y) * kScale / node_edge)) - y;
      const std::int64_t dz = std::int64_t(std::floor(double(Z) * kScale / node_edge)) - z0;
      if (dx < 0 || dx >= ncols || dy < 0 || dy >= ncols || dz < 0 || dz >= nz) continue;
      const std::int64_t line = std::int64_t(std::floor((px - o_.corner[0]) / 400.0));  // flight lines along y, 400 m apart
      const double across = px - o_.corner[0] - (double(line) + 0.5) * 400.0;
      const double angle = std::atan2(across, 1000.0) * 180.0 / 3.141592653589793;  // from 1,000 m up
      const double t = 3.0e8 + double(line) * 900.0 + (py - o_.corner[1]) / 60.0;  // 60 m/s along the line
      const double shade = unit(mix(h ^ 3));
      std::uint16_t intensity = 0, rgb[3] = {0, 0, 0};
      if (cls == 6) {
        intensity = std::uint16_t(1800 + 700 * shade);
        const double roof = unit(hash(o_.seed, std::uint64_t(std::int64_t(px / 64.0)), std::uint64_t(std::int64_t(py / 64.0)), 9));
        rgb[0] = std::uint16_t(roof < 0.5 ? 38000 + 8000 * shade : 30000 + 6000 * shade);
        rgb[1] = std::uint16_t(roof < 0.5 ? 20000 + 5000 * shade : 30000 + 6000 * shade);
        rgb[2] = std::uint16_t(roof < 0.5 ? 15000 + 4000 * shade : 31000 + 6000 * shade);
      } else if (cls == 5) {
        intensity = std::uint16_t(400 + 400 * shade);
        rgb[0] = std::uint16_t(9000 + 5000 * shade), rgb[1] = std::uint16_t(22000 + 9000 * shade), rgb[2] = std::uint16_t(8000 + 4000 * shade);
      } else {
        intensity = std::uint16_t(900 + 600 * shade);
        const double up = std::clamp((pz - 100.0) / 230.0, 0.0, 1.0);
        rgb[0] = std::uint16_t(20000 + 18000 * up + 4000 * shade), rgb[1] = std::uint16_t(28000 + 6000 * up + 4000 * shade);
        rgb[2] = std::uint16_t(14000 + 8000 * up + 3000 * shade);
      }
      std::memset(rec, 0, kRecord);
      store(rec, X), store(rec + 4, Y), store(rec + 8, Z);
      store(rec + 12, intensity);
      rec[14] = char(ret | returns << 4);
      rec[16] = char(cls);
      store(rec + 18, std::int16_t(std::lround(angle / 0.006)));
      store(rec + 20, std::uint16_t(line + 1));
      store(rec + 22, t);
      std::memcpy(rec + 30, rgb, 6);
      std::vector<char>& o = *out[std::size_t(dx + ncols * dy + ncols * ncols * dz)];
      o.insert(o.end(), rec, rec + kRecord);
    }
  }
}

void TerrainScan::node_records(const CopcKey& key, std::vector<char>& out) const {
  std::vector<char>* one[1] = {&out};
  sample(key.level, key.x, key.y, key.z, 1, one);
}

void TerrainScan::children_records(const CopcKey& parent, std::array<std::vector<char>, 8>& out) const {
  std::vector<char>* all[8];
  for (std::size_t i = 0; i < 8; ++i) all[i] = &out[i];
  sample(parent.level + 1, 2 * parent.x, 2 * parent.y, 2 * parent.z, 2, all);
}

StatusOr<TerrainWrite> write_terrain_copc(const TerrainScan& scan, const std::string& path, int depth, std::uint32_t page_entries,
                                          bool keep_keys, const std::function<void(int, std::size_t, std::uint64_t)>& progress) {
  CopcStreamHeader header = scan.header();
  header.page_entries = page_entries;
  PX_ASSIGN_OR_RETURN(CopcStreamWriter w, CopcStreamWriter::open(path, header));
  TerrainWrite out;
  std::vector<char> root;
  scan.node_records(CopcKey{}, root);
  PX_RETURN_IF_ERROR(w.add_node(CopcKey{}, root));
  if (keep_keys) out.keys.push_back(CopcKey{});
  std::vector<CopcKey> frontier = {CopcKey{}};
  if (progress) progress(0, w.nodes(), w.points());
  for (int level = 1; level <= depth; ++level) {
    std::vector<CopcKey> next;
    for (std::size_t b = 0; b < frontier.size(); b += kBatch) {
      const std::size_t e = std::min(frontier.size(), b + kBatch);
      std::vector<std::array<std::vector<char>, 8>> made(e - b);
      tbb::parallel_for(b, e, [&](std::size_t i) { scan.children_records(frontier[i], made[i - b]); });
      std::vector<CopcNodeRecords> batch;
      for (std::size_t i = b; i < e; ++i)
        for (std::int32_t c = 0; c < 8; ++c) {
          if (made[i - b][std::size_t(c)].empty()) continue;
          const CopcKey& p = frontier[i];
          batch.push_back({CopcKey{level, 2 * p.x + (c & 1), 2 * p.y + ((c >> 1) & 1), 2 * p.z + (c >> 2)}, made[i - b][std::size_t(c)]});
        }
      PX_RETURN_IF_ERROR(w.add_nodes(batch));
      for (const CopcNodeRecords& n : batch) {
        next.push_back(n.key);
        if (keep_keys) out.keys.push_back(n.key);
      }
    }
    frontier = std::move(next);
    if (progress) progress(level, w.nodes(), w.points());
  }
  out.points = w.points();
  PX_ASSIGN_OR_RETURN(out.plan, w.finish());
  return out;
}

}  // namespace px::test
