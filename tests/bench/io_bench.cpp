// Reader throughput (items_per_second = points). Run one core: taskset -c 0 build/bin/px_io_bench
// The dragon (tools/fetch-data.sh) is parsed as shipped (ASCII) and after write_ply turned it
// into binary little-endian float xyz (+ uchar rgb); a synthetic 5 M point file has no data to fetch.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <unistd.h>

#include "file_io.h"
#include "ply.h"

namespace px {
namespace {

const std::string kDragon = std::string(PX_DATA_DIR) + "/dragon_vrip.ply";

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("px_io_bench_" + std::to_string(::getpid()) + "_" + name)).string();
}

// The bytes write_ply makes of cloud (with or without colour); empty when it fails.
std::vector<char> binary_bytes(PointCloud cloud, bool color) {
  cloud.color.clear();
  if (color)
    for (std::size_t i = 0; i < cloud.size(); ++i)
      cloud.color.push_back(pack_rgba(std::uint8_t(i), std::uint8_t(i >> 8), std::uint8_t(i >> 16)));
  const std::string path = temp_path(color ? "rgb.ply" : "xyz.ply");
  std::vector<char> bytes;
  if (write_ply(path, cloud).ok()) {
    if (auto r = read_file(path); r.ok()) bytes = std::move(r).value();
  }
  std::filesystem::remove(path);
  return bytes;
}

const std::vector<char>& dragon_ascii() {
  static const std::vector<char> bytes = [] {
    auto r = read_file(kDragon);
    return r.ok() ? std::move(r).value() : std::vector<char>{};
  }();
  return bytes;
}

const PointCloud* dragon_cloud() {
  static const StatusOr<PointCloud> cloud = dragon_ascii().empty() ? StatusOr<PointCloud>(Status::error("absent"))
                                                                    : parse_ply(dragon_ascii(), kDragon);
  return cloud.ok() ? &cloud.value() : nullptr;
}

const std::vector<char>& dragon_binary(bool color) {
  static const std::vector<char> xyz = dragon_cloud() ? binary_bytes(*dragon_cloud(), false) : std::vector<char>{};
  static const std::vector<char> rgb = dragon_cloud() ? binary_bytes(*dragon_cloud(), true) : std::vector<char>{};
  return color ? rgb : xyz;
}

// 5 M points on a noisy sphere of 10 m radius, with colour.
const std::vector<char>& synthetic_binary() {
  static const std::vector<char> bytes = [] {
    PointCloud c;
    const std::size_t n = 5'000'000;
    c.reserve(n);
    for (std::size_t i = 0; i < n; ++i) {
      const double t = double(i) * 2.399963, u = 1.0 - 2.0 * (double(i) + 0.5) / double(n);
      const double s = std::sqrt(1.0 - u * u), r = 10.0 + 0.01 * double(i % 97);
      c.push(float(r * s * std::cos(t)), float(r * s * std::sin(t)), float(r * u));
    }
    return binary_bytes(c, true);
  }();
  return bytes;
}

void parse(benchmark::State& state, const std::vector<char>& bytes, const char* what) {
  if (bytes.empty()) { state.SkipWithError((std::string(what) + " unavailable (run tools/fetch-data.sh)").c_str()); return; }
  std::size_t points = 0;
  for (auto _ : state) {
    StatusOr<PointCloud> r = parse_ply(bytes, what);
    if (!r.ok()) { state.SkipWithError(r.status().message().c_str()); return; }
    points = r.value().size();
    benchmark::DoNotOptimize(r.value().x.data());
  }
  state.SetItemsProcessed(std::int64_t(state.iterations()) * std::int64_t(points));
  state.SetBytesProcessed(std::int64_t(state.iterations()) * std::int64_t(bytes.size()));
  state.counters["points"] = double(points);
}

void BM_PlyDragonAscii(benchmark::State& state) { parse(state, dragon_ascii(), "dragon (ascii)"); }
void BM_PlyDragonBinaryXyz(benchmark::State& state) { parse(state, dragon_binary(false), "dragon (binary xyz)"); }
void BM_PlyDragonBinaryXyzRgb(benchmark::State& state) { parse(state, dragon_binary(true), "dragon (binary xyz rgb)"); }
void BM_PlySynthetic5MBinaryXyzRgb(benchmark::State& state) { parse(state, synthetic_binary(), "synthetic 5M (binary xyz rgb)"); }

// The whole read_ply(path), file system included (page cache warm after the first run).
void BM_ReadPlySynthetic5M(benchmark::State& state) {
  const std::vector<char>& bytes = synthetic_binary();
  const std::string path = temp_path("synthetic.ply");
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f || std::fwrite(bytes.data(), 1, bytes.size(), f) != bytes.size()) {
    if (f) std::fclose(f);
    state.SkipWithError("cannot write the temporary file");
    return;
  }
  std::fclose(f);
  std::size_t points = 0;
  for (auto _ : state) {
    StatusOr<PointCloud> r = read_ply(path);
    if (!r.ok()) { state.SkipWithError(r.status().message().c_str()); break; }
    points = r.value().size();
  }
  std::filesystem::remove(path);
  state.SetItemsProcessed(std::int64_t(state.iterations()) * std::int64_t(points));
}

BENCHMARK(BM_PlyDragonAscii)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlyDragonBinaryXyz)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlyDragonBinaryXyzRgb)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlySynthetic5MBinaryXyzRgb)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ReadPlySynthetic5M)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace px

BENCHMARK_MAIN();
