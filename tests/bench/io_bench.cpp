// Reader and writer throughput (items_per_second = points). Run one core: taskset -c 0 build/bin/px_io_bench
// The dragon (tools/fetch-data.sh) is parsed as shipped (ASCII) and after write_ply turned it
// into binary little-endian float xyz (+ uchar rgb); a synthetic 5 M point file has no data to fetch.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <unistd.h>

#include "io/copc_writer.h"
#include "io/draco.h"
#include "io/file_io.h"
#include "io/las.h"
#include "io/las_writer.h"
#include "io/ply.h"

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

// Draco: the dragon written by write_draco (sequential encoding, order kept) at `bits`
// position bits, decoded; bits_per_point = file bits / points.
void BM_DracoDragon(benchmark::State& state) {
  const int bits = int(state.range(0));
  if (!dragon_cloud()) { state.SkipWithError("dragon unavailable (run tools/fetch-data.sh)"); return; }
  const std::string path = temp_path("dragon" + std::to_string(bits) + ".drc");
  std::vector<char> bytes;
  if (Status w = write_draco(path, *dragon_cloud(), bits); !w.ok()) { state.SkipWithError(w.message().c_str()); return; }
  if (auto r = read_file(path); r.ok()) bytes = std::move(r).value();
  std::filesystem::remove(path);
  std::size_t points = 0;
  for (auto _ : state) {
    StatusOr<PointCloud> r = parse_draco(bytes, "dragon.drc");
    if (!r.ok()) { state.SkipWithError(r.status().message().c_str()); return; }
    points = r.value().size();
    benchmark::DoNotOptimize(r.value().x.data());
  }
  state.SetItemsProcessed(std::int64_t(state.iterations()) * std::int64_t(points));
  state.counters["bits_per_point"] = 8.0 * double(bytes.size()) / double(std::max<std::size_t>(1, points));
  state.counters["file_bytes"] = double(bytes.size());
}

// LAS 1.2, point format 3 (RGB), 2 M points, written here record by record.
void BM_LasFormat3(benchmark::State& state) {
  static const std::vector<char> bytes = [] {
    const std::uint32_t n = 2'000'000, rec = 34, hs = 227;
    std::vector<char> b(hs + std::size_t(n) * rec, 0);
    auto put = [&](std::size_t at, const auto& v) { std::memcpy(b.data() + at, &v, sizeof v); };
    std::memcpy(b.data(), "LASF", 4);
    b[24] = 1; b[25] = 2;
    put(94, std::uint16_t(hs)); put(96, hs); put(100, std::uint32_t(0)); b[104] = 3; put(105, std::uint16_t(rec)); put(107, n);
    for (int k = 0; k < 3; ++k) { put(131 + 8 * k, 0.001); put(155 + 8 * k, k == 0 ? 500000.0 : k == 1 ? 4000000.0 : 0.0); }
    for (std::uint32_t i = 0; i < n; ++i) {
      const std::size_t at = hs + std::size_t(i) * rec;
      put(at, std::int32_t(i % 10007)); put(at + 4, std::int32_t(i / 10007)); put(at + 8, std::int32_t(i % 311));
      put(at + 28, std::uint16_t(i * 7)); put(at + 30, std::uint16_t(i * 13)); put(at + 32, std::uint16_t(i * 17));
    }
    return b;
  }();
  std::size_t points = 0;
  for (auto _ : state) {
    StatusOr<PointCloud> r = parse_las(bytes, "synthetic.las");
    if (!r.ok()) { state.SkipWithError(r.status().message().c_str()); return; }
    points = r.value().size();
    benchmark::DoNotOptimize(r.value().x.data());
  }
  state.SetItemsProcessed(std::int64_t(state.iterations()) * std::int64_t(points));
}

// LAZ: a real scan of the shared data read, tiled east `tiles` times (each copy shifted by the
// scan's width) to 10 M points, written by our own LAS writer as LAZ (chunks of 50,000) and
// decoded by parse_las (chunks in parallel on TBB's threads, as `info` and `render` read it).
// Made here, never committed. kind 0: autzen_trim.las x 91 (format 3, items v2: POINT10
// GPSTIME11 RGB12), 10,010,000 points; kind 1: las_with_several_extra_byte_bloc.laz x 15
// (format 8 read, written as 7, items v3: POINT14 RGB14), 10,465,815 points.
// The scan of `kind` tiled to 10 M points (empty when the data is missing).
const PointCloud& tiled_cloud(int kind) {
  static PointCloud clouds[2];
  PointCloud& c = clouds[kind];
  if (c.size() > 0) return c;
  const std::string name = kind == 0 ? "/PDAL/test/data/las/autzen_trim.las" : "/PDAL/test/data/laz/las_with_several_extra_byte_bloc.laz";
  const std::size_t tiles = kind == 0 ? 91 : 15;
  StatusOr<std::vector<char>> in = read_file(std::string(PX_LAZ_DATA_DIR) + name);
  if (!in.ok()) return c;
  StatusOr<PointCloud> one = parse_las(in.value(), name);
  if (!one.ok()) return c;
  const PointCloud& a = one.value();
  c = a;
  const Bounds b = bounds(a);
  const float width = std::ceil(b.extent()[0] + 1.0f);
  auto tile = [&](auto& dst, const auto& src) {
    dst.reserve(src.size() * tiles);
    for (std::size_t t = 1; t < tiles; ++t) dst.insert(dst.end(), src.begin(), src.end());
  };
  tile(c.x, a.x), tile(c.y, a.y), tile(c.z, a.z), tile(c.intensity, a.intensity), tile(c.classification, a.classification);
  tile(c.class_flags, a.class_flags), tile(c.return_number, a.return_number), tile(c.return_count, a.return_count);
  tile(c.scan_angle, a.scan_angle), tile(c.gps_time, a.gps_time), tile(c.color16, a.color16), tile(c.color, a.color);
  for (std::size_t t = 1; t < tiles; ++t)
    for (std::size_t i = 0; i < a.size(); ++i) c.x[t * a.size() + i] += float(t) * width;
  return c;
}

const std::vector<char>& laz_file(int kind) {
  static std::vector<char> files[2];
  std::vector<char>& out = files[kind];
  if (!out.empty()) return out;
  const PointCloud& c = tiled_cloud(kind);
  if (c.size() == 0) return out;
  LasWriteOptions o;
  o.compress = true;
  StatusOr<std::vector<char>> laz = encode_las(c, o, "tiled.laz");
  if (laz.ok()) out = std::move(laz).value();
  return out;
}

void BM_LazDecode10M(benchmark::State& state) {
  const std::vector<char>& bytes = laz_file(int(state.range(0)));
  if (bytes.empty()) { state.SkipWithError("the shared LAZ data is missing (../shared/data/laz)"); return; }
  std::size_t points = 0;
  for (auto _ : state) {
    StatusOr<PointCloud> r = parse_las(bytes, "tiled.laz");
    if (!r.ok()) { state.SkipWithError(r.status().message().c_str()); return; }
    points = r.value().size();
    benchmark::DoNotOptimize(r.value().x.data());
  }
  state.SetItemsProcessed(std::int64_t(state.iterations()) * std::int64_t(points));
  state.counters["file_bytes"] = double(bytes.size());
}

// Writing the same 10 M points (kind as above) as LAZ (encode_las, chunks of 50,000, as
// `convert OUT.laz` does) and as COPC (encode_copc: the octree, its nodes as variable chunks,
// as `convert OUT.copc.laz` does), into memory; file_bytes the result's size.
void BM_LazEncode10M(benchmark::State& state) {
  const PointCloud& c = tiled_cloud(int(state.range(0)));
  if (c.size() == 0) { state.SkipWithError("the shared LAZ data is missing (../shared/data/laz)"); return; }
  std::size_t bytes = 0;
  for (auto _ : state) {
    LasWriteOptions o;
    o.compress = true;
    StatusOr<std::vector<char>> laz = encode_las(c, o, "tiled.laz");
    if (!laz.ok()) { state.SkipWithError(laz.status().message().c_str()); return; }
    bytes = laz.value().size();
    benchmark::DoNotOptimize(laz.value().data());
  }
  state.SetItemsProcessed(std::int64_t(state.iterations()) * std::int64_t(c.size()));
  state.counters["file_bytes"] = double(bytes);
}

void BM_CopcEncode10M(benchmark::State& state) {
  const PointCloud& c = tiled_cloud(int(state.range(0)));
  if (c.size() == 0) { state.SkipWithError("the shared LAZ data is missing (../shared/data/laz)"); return; }
  CopcWritePlan plan;
  std::size_t bytes = 0;
  for (auto _ : state) {
    StatusOr<std::vector<char>> copc = encode_copc(c, {}, "tiled.copc.laz", &plan);
    if (!copc.ok()) { state.SkipWithError(copc.status().message().c_str()); return; }
    bytes = copc.value().size();
    benchmark::DoNotOptimize(copc.value().data());
  }
  state.SetItemsProcessed(std::int64_t(state.iterations()) * std::int64_t(c.size()));
  state.counters["file_bytes"] = double(bytes);
  state.counters["nodes"] = double(plan.nodes);
  state.counters["depth"] = double(plan.depth);
}

BENCHMARK(BM_PlyDragonAscii)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DracoDragon)->Arg(11)->Arg(14)->Arg(16)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LasFormat3)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LazDecode10M)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_LazEncode10M)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_CopcEncode10M)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PlyDragonBinaryXyz)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlyDragonBinaryXyzRgb)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlySynthetic5MBinaryXyzRgb)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ReadPlySynthetic5M)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace px

BENCHMARK_MAIN();
