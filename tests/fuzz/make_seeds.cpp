// Seeds for the fuzz targets whose inputs only the project's own writers make:
//   px_fuzz_seeds TARGET DIR   writes valid inputs of fuzz_TARGET into DIR (tools/fuzz.sh)
// frame: stream messages of small frames (encode_frame); curve_keys: the files `parallax
// keygen` writes; pxlod: level-of-detail caches of small clouds (made for seeds.h's key and
// stamp); vdb_reply: the replies parse_vdb's child sends (a cloud with and without colour
// and intensity, none, an error).
#include <fcntl.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "io/vdb_internal.h"
#include "lod/lod.h"
#include "seeds.h"
#include "source/large_scan_internal.h"
#include "stream/curve_keys.h"
#include "stream/frame_codec.h"

namespace fs = std::filesystem;

namespace {

// A small wavy sheet with colour and radius, n points.
px::PointCloud sheet(std::size_t n) {
  px::PointCloud c;
  const std::size_t side = std::size_t(std::ceil(std::sqrt(double(n))));
  for (std::size_t i = 0; i < n; ++i) {
    const float u = float(i % side) / float(side), v = float(i / side) / float(side);
    c.push(u, v, 0.1f * std::sin(6.0f * u) - 0.2f);
    c.color.push_back(px::pack_rgba(std::uint8_t(i * 3), std::uint8_t(i * 7), std::uint8_t(200 - i % 100)));
    c.radius.push_back(0.004f + 0.0001f * float(i % 7));
  }
  c.has_file_color = true;
  return c;
}

bool write(const fs::path& path, const std::vector<char>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), std::streamsize(bytes.size()));
  return bool(out);
}

int frame(const fs::path& dir) {
  int seq = 0;
  for (const std::size_t n : {1, 7, 64, 500}) {
    px::FrameEncoding e;
    if (n == 64) e.speed = 0;
    if (n == 7) e.quant_bits = 4;
    const auto m = px::encode_frame(sheet(n), std::uint64_t(seq++), e);
    if (!m.ok() || !write(dir / ("seed_frame_" + std::to_string(n) + ".pxf"), m.value())) return 1;
  }
  // Version 2: a frame's chunks one after another in one file (fuzz_frame.cpp splits them),
  // in both codecs, of one chunk and of several.
  for (const px::PayloadCodec codec : {px::PayloadCodec::Zstd, px::PayloadCodec::Draco}) {
    for (const std::size_t chunk_points : {std::size_t(1000), std::size_t(150)}) {
      px::FrameEncoding e;
      e.codec = codec;
      e.chunk_points = chunk_points;
      const auto m = px::encode_chunks(px::split_frame(sheet(500), chunk_points), std::uint64_t(seq++), e);
      if (!m.ok()) return 1;
      std::vector<char> all;
      for (const std::vector<char>& chunk : m.value()) all.insert(all.end(), chunk.begin(), chunk.end());
      if (!write(dir / ("seed_chunks_" + std::string(px::codec_name(codec)) + "_" + std::to_string(m.value().size()) + ".pxf"), all))
        return 1;
    }
  }
  return 0;
}

int curve_keys(const fs::path& dir) {
  const fs::path keys = fs::temp_directory_path() / ("px_fuzz_seeds_" + std::to_string(::getpid()));
  if (!px::keygen(keys.string(), "panel").ok()) return 1;
  int i = 0;
  for (const char* f : {"server.key", "server.pub", "clients/panel.pub", "panel/client.key"})
    fs::copy_file(keys / f, dir / ("seed_" + std::to_string(i++) + "_" + fs::path(f).filename().string()),
                  fs::copy_options::overwrite_existing);
  fs::remove_all(keys);
  return 0;
}

int pxlod(const fs::path& dir) {
  px::large_scan_detail::CacheHead h;
  h.stamp = {px::fuzz::kPxlodFileSize, px::fuzz::kPxlodFileTimeNs};
  h.placement.scale = 1.0;
  h.color = px::ColorUse{px::ColorMode::Rgb, px::Axis::Y};
  for (const std::size_t n : {40, 900}) {
    const px::PointCloud c = sheet(n);
    h.points = n;
    px::LodBuildOptions o;
    o.method = px::LodMethod::Hash;
    o.keep_input = false;
    o.finest_cell = 0.02f;
    const px::Lod lod = px::build_lod(c, o);
    if (!write(dir / ("seed_" + std::to_string(n) + ".pxlod"), px::large_scan_detail::cache_bytes(px::fuzz::kPxlodKey, h, lod)))
      return 1;
  }
  return 0;
}

int vdb_reply(const fs::path& dir) {
  px::PointCloud plain = sheet(5);
  plain.color.clear();
  plain.has_file_color = false;
  px::PointCloud bright = sheet(6);
  bright.intensity.assign(6, 0.5f);
  bright.origin = {1000.0, -20.0, 3.5};
  const std::vector<std::pair<std::string, px::StatusOr<px::PointCloud>>> replies = {
      {"color", sheet(9)}, {"plain", plain}, {"intensity", bright}, {"empty", px::PointCloud{}},
      {"error", px::Status::error("fuzz.vdb: no PointDataGrid")}};
  for (const auto& [name, r] : replies) {
    const fs::path path = dir / ("seed_" + name + ".reply");
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) return 1;
    const bool ok = px::vdb_detail::send_reply(fd, r);
    if (::close(fd) != 0 || !ok) return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: px_fuzz_seeds frame|curve_keys|pxlod|vdb_reply DIR\n");
    return 2;
  }
  const std::string target = argv[1];
  const fs::path dir = argv[2];
  const int rc = target == "frame"        ? frame(dir)
                 : target == "curve_keys" ? curve_keys(dir)
                 : target == "pxlod"      ? pxlod(dir)
                 : target == "vdb_reply"  ? vdb_reply(dir)
                                          : 2;
  if (rc != 0) std::fprintf(stderr, "px_fuzz_seeds: %s: failed\n", target.c_str());
  return rc;
}
