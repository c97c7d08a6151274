// Writes the synthetic terrain scan (tests/support/terrain_scan.h) as COPC node by node with
// the streaming writer (io/copc_writer.h CopcStreamWriter), and prints its speed: the
// benchmark's 1 G-point file (docs/io-lod.md "COPC out"). Not a test. Usage:
//   px_copc_terrain OUT.copc.laz [--depth D (8: 1.07 G points)] [--seed S] [--page-entries N]
// A line a level on stderr (nodes and points so far, seconds); then one line on stdout:
// points, nodes, pages, bytes, seconds, points/s. Peak memory: run it under /usr/bin/time -v.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>

#include "support/terrain_scan.h"

int main(int argc, char** argv) {
  if (argc < 2 || argv[1][0] == '-') {
    std::fprintf(stderr, "usage: px_copc_terrain OUT.copc.laz [--depth D] [--seed S] [--page-entries N]\n");
    return 2;
  }
  int depth = 8;
  px::test::TerrainScanOptions options;
  std::uint32_t page_entries = 8192;
  for (int i = 2; i < argc; i += 2) {
    if (i + 1 >= argc) {
      std::fprintf(stderr, "px_copc_terrain: %s needs a value\n", argv[i]);
      return 2;
    }
    char* end = nullptr;
    const unsigned long long v = std::strtoull(argv[i + 1], &end, 10);
    if (*end != '\0' || end == argv[i + 1]) {
      std::fprintf(stderr, "px_copc_terrain: %s: not a whole number: %s\n", argv[i], argv[i + 1]);
      return 2;
    }
    if (!std::strcmp(argv[i], "--depth") && v <= 14) depth = int(v);
    else if (!std::strcmp(argv[i], "--seed")) options.seed = v;
    else if (!std::strcmp(argv[i], "--page-entries") && v >= 1 && v <= 0xFFFFFFFFull) page_entries = std::uint32_t(v);
    else {
      std::fprintf(stderr, "px_copc_terrain: %s %s: unknown option or out of range (--depth 0..14, --seed, --page-entries >= 1)\n",
                   argv[i], argv[i + 1]);
      return 2;
    }
  }
  const px::test::TerrainScan scan(options);
  const auto t0 = std::chrono::steady_clock::now();
  auto seconds = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  px::StatusOr<px::test::TerrainWrite> w =
      px::test::write_terrain_copc(scan, argv[1], depth, page_entries, false, [&](int level, std::size_t nodes, std::uint64_t points) {
        std::fprintf(stderr, "level %d: %zu nodes, %llu points, %.1f s\n", level, nodes, static_cast<unsigned long long>(points),
                     seconds());
      });
  if (!w.ok()) {
    std::fprintf(stderr, "px_copc_terrain: %s\n", w.status().message().c_str());
    return 1;
  }
  const double s = seconds();
  const auto bytes = std::filesystem::file_size(argv[1]);
  std::printf("%llu points, %zu nodes, %zu pages, depth %d, %llu bytes, %.1f s, %.3g points/s\n",
              static_cast<unsigned long long>(w.value().points), w.value().plan.nodes, w.value().plan.pages, w.value().plan.depth,
              static_cast<unsigned long long>(bytes), s, double(w.value().points) / s);
  return 0;
}
