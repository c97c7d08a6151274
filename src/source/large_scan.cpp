#include "source/large_scan.h"

#include <sys/stat.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <span>
#include <vector>

#include <nlohmann/json.hpp>

#include "io/file_io.h"
#include "io/ply.h"
#include "lod/lod_view.h"
#include "source/large_scan_internal.h"

namespace px {
namespace {

using large_scan_detail::CacheHead;
using large_scan_detail::FileStamp;

constexpr char kMagic[8] = {'P', 'X', 'L', 'O', 'D', '\0', '\1', '\0'};  // format 1

std::uint64_t fnv1a(std::span<const char> bytes, std::uint64_t h = 0xcbf29ce484222325ull) {
  for (const char c : bytes) h = (h ^ std::uint8_t(c)) * 0x100000001b3ull;
  return h;
}

StatusOr<FileStamp> stamp_of(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return Status::error(path + ": " + std::strerror(errno));
  return FileStamp{std::uint64_t(st.st_size), std::int64_t(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec};
}

// Appends plain values and arrays; the reader below checks every size against what remains.
class Writer {
 public:
  template <typename T>
  void put(const T& v) { append(&v, sizeof v); }
  template <typename T>
  void put_array(const std::vector<T>& v) { append(v.data(), v.size() * sizeof(T)); }
  void append(const void* p, std::size_t n) {
    const char* c = static_cast<const char*>(p);
    bytes.insert(bytes.end(), c, c + n);
  }
  std::vector<char> bytes;
};

class Reader {
 public:
  explicit Reader(std::span<const char> b) : b_(b) {}
  template <typename T>
  bool get(T& v) { return take(&v, sizeof v); }
  template <typename T>
  bool get_array(std::vector<T>& v, std::uint64_t n) {
    if (n > (b_.size() - pos_) / sizeof(T)) return false;
    v.resize(std::size_t(n));
    return take(v.data(), std::size_t(n) * sizeof(T));
  }
  bool take(void* p, std::size_t n) {
    if (n > b_.size() - pos_) return false;
    if (n == 0) return true;  // (an empty array's data() may be null, which memcpy must not get)
    std::memcpy(p, b_.data() + pos_, n);
    pos_ += n;
    return true;
  }
  std::size_t pos() const { return pos_; }

 private:
  std::span<const char> b_;
  std::size_t pos_ = 0;
};

void write_lod(Writer& w, const Lod& lod) {
  w.put(std::int32_t(lod.depth));
  w.put(std::uint32_t(lod.method));
  w.put(std::uint64_t(lod.chunk_count()));
  w.put_array(lod.chunk_bounds);
  w.put(std::uint64_t(lod.levels.size()));
  for (const LodLevel& lv : lod.levels) {
    w.put(lv.cell);
    w.put(std::uint64_t(lv.size()));
    w.put_array(lv.chunk_begin);
    w.put_array(lv.chunk_max_radius);
    w.put_array(lv.points.x);
    w.put_array(lv.points.y);
    w.put_array(lv.points.z);
    w.put_array(lv.points.color);
    w.put_array(lv.points.radius);
  }
}

bool read_lod(Reader& r, Lod& lod) {
  std::int32_t depth = 0;
  std::uint32_t method = 0;
  std::uint64_t chunks = 0, levels = 0;
  if (!r.get(depth) || !r.get(method) || !r.get(chunks) || depth < kChunkDepth || depth > kMaxDepth || method > 2 ||
      chunks > (std::uint64_t(1) << (3 * kChunkDepth)) || !r.get_array(lod.chunk_bounds, chunks) || !r.get(levels) ||
      levels == 0 || levels > std::uint64_t(kMaxDepth))
    return false;
  lod.depth = depth;
  lod.method = LodMethod(method);
  lod.levels.resize(std::size_t(levels));
  for (LodLevel& lv : lod.levels) {
    std::uint64_t n = 0;
    PointCloud& p = lv.points;
    if (!r.get(lv.cell) || !r.get(n) || n >= (std::uint64_t(1) << 32) || !r.get_array(lv.chunk_begin, chunks + 1) ||
        !r.get_array(lv.chunk_max_radius, chunks) || !r.get_array(p.x, n) || !r.get_array(p.y, n) || !r.get_array(p.z, n) ||
        !r.get_array(p.color, n) || !r.get_array(p.radius, n))
      return false;
    // The chunk ranges must partition the level: views index the points by them.
    if (lv.chunk_begin.front() != 0 || lv.chunk_begin.back() != n) return false;
    for (std::size_t k = 0; k + 1 < lv.chunk_begin.size(); ++k)
      if (lv.chunk_begin[k] > lv.chunk_begin[k + 1]) return false;
    if (!(lv.cell > 0)) return false;
  }
  return true;
}

}  // namespace

namespace large_scan_detail {

std::vector<char> cache_bytes(const std::string& key, const CacheHead& h, const Lod& lod) {
  Writer w;
  w.append(kMagic, sizeof kMagic);
  w.put(std::uint64_t(key.size()));
  w.append(key.data(), key.size());
  w.put(h.stamp.size);
  w.put(h.stamp.mtime_ns);
  for (double c : h.placement.centre) w.put(c);
  w.put(h.placement.scale);
  w.put(std::uint32_t(h.color.mode));
  w.put(std::uint32_t(h.color.up));
  w.put(h.points);
  w.put(h.dropped);
  w.put(std::uint32_t(h.has_file_color));
  write_lod(w, lod);
  w.put(fnv1a(w.bytes));
  return std::move(w.bytes);
}

std::optional<Lod> parse_cache(std::span<const char> b, const std::string& path, const std::string& key, const FileStamp& stamp,
                               CacheHead& h, std::string& note) {
  const auto damaged = [&](const std::string& what) {
    note = path + ": " + what + "; rebuilt";
    return std::nullopt;
  };
  if (b.size() < sizeof kMagic + 16 || std::memcmp(b.data(), kMagic, sizeof kMagic) != 0)
    return damaged("not a level-of-detail cache of this version");
  std::uint64_t sum = 0;
  std::memcpy(&sum, b.data() + b.size() - sizeof sum, sizeof sum);
  if (fnv1a(b.first(b.size() - sizeof sum)) != sum) return damaged("damaged (checksum)");
  Reader r(b.first(b.size() - sizeof sum));
  char magic[sizeof kMagic];
  std::uint64_t key_size = 0;
  r.take(magic, sizeof magic);
  std::string stored;
  if (!r.get(key_size) || key_size > b.size()) return damaged("damaged (key)");
  stored.resize(std::size_t(key_size));
  if (!r.take(stored.data(), stored.size())) return damaged("damaged (key)");
  if (stored != key) return damaged("made for another file or display");
  std::uint32_t mode = 0, up = 0, color = 0;
  if (!r.get(h.stamp.size) || !r.get(h.stamp.mtime_ns)) return damaged("damaged (header)");
  if (h.stamp.size != stamp.size || h.stamp.mtime_ns != stamp.mtime_ns) {
    note = "the file changed since its level-of-detail cache was made (size or modification time): rebuilt";
    return std::nullopt;
  }
  for (double& c : h.placement.centre) r.get(c);
  r.get(h.placement.scale);
  if (!r.get(mode) || !r.get(up) || !r.get(h.points) || !r.get(h.dropped) || !r.get(color) || mode > 4 || up > 2)
    return damaged("damaged (header)");
  h.color.mode = ColorMode(mode);
  h.color.up = Axis(up);
  h.has_file_color = color != 0;
  Lod lod;
  if (!read_lod(r, lod) || r.pos() != b.size() - sizeof sum) return damaged("damaged (levels)");
  for (LodLevel& lv : lod.levels) lv.points.has_file_color = h.has_file_color;
  return lod;
}

}  // namespace large_scan_detail

namespace {

Status write_cache(const std::string& path, const std::string& key, const CacheHead& h, const Lod& lod) {
  const std::vector<char> bytes = large_scan_detail::cache_bytes(key, h, lod);
  const std::string tmp = path + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) return Status::error(tmp + ": cannot write the level-of-detail cache: " + std::strerror(errno));
  const bool ok = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
  if (std::fclose(f) != 0 || !ok) {
    std::remove(tmp.c_str());
    return Status::error(tmp + ": writing the level-of-detail cache failed (disk full?)");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::remove(tmp.c_str());
    return Status::error(path + ": cannot put the level-of-detail cache in place: " + ec.message());
  }
  return ok_status();
}

// The cache of key, or why it cannot be used ("" in note: there is none).
std::optional<Lod> read_cache(const std::string& path, const std::string& key, const FileStamp& stamp, CacheHead& h,
                              std::string& note) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return std::nullopt;
  StatusOr<MappedFile> file = MappedFile::open(path);
  if (!file.ok()) {
    note = file.status().message();
    return std::nullopt;
  }
  std::optional<Lod> lod = large_scan_detail::parse_cache(file.value().bytes(), path, key, stamp, h, note);
  if (const Status whole = file.value().intact(); !whole.ok()) {  // (what was made of it is not used)
    note = whole.message();
    return std::nullopt;
  }
  return lod;
}

std::string cache_key(const std::string& path, const Display& d, const LargeScanOptions& o) {
  std::error_code ec;
  const std::filesystem::path abs = std::filesystem::weakly_canonical(path, ec);
  const nlohmann::json key = {{"file", ec ? path : abs.string()},
                              {"display", nlohmann::json::parse(display_to_json(d))},
                              {"tolerance_px", o.tolerance_px},
                              {"fit", o.fit == FitMode::Auto ? "auto" : "none"},
                              {"up", o.policy.up ? axis_name(*o.policy.up) : "format"},
                              {"color", color_mode_name(o.policy.mode)}};
  return key.dump();
}

}  // namespace

StatusOr<LargeScan> open_large_scan(const std::string& path, const Display& d, const LargeScanOptions& o) {
  if (o.policy.mode != ColorMode::Auto && o.policy.mode != ColorMode::Rgb)
    return Status::error("the out-of-core level of detail is coloured by the file's own colour (rgb), not by " +
                         std::string(color_mode_name(o.policy.mode)));
  PX_ASSIGN_OR_RETURN(const FileStamp stamp, stamp_of(path));
  // The folder is made only when there is a cache to write: a failed build leaves nothing.
  std::error_code ec;
  if (std::filesystem::exists(o.cache_dir, ec) && !std::filesystem::is_directory(o.cache_dir, ec))
    return Status::error(o.cache_dir + ": cannot create the level-of-detail cache folder: a file is in the way");
  const std::string key = cache_key(path, d, o);
  char hash[17];
  std::snprintf(hash, sizeof hash, "%016llx", static_cast<unsigned long long>(fnv1a(key)));
  LargeScan scan;
  scan.cache_path = (std::filesystem::path(o.cache_dir) / (std::filesystem::path(path).filename().string() + "-" + hash + ".pxlod")).string();

  CacheHead head;
  std::optional<Lod> cached =
      scan.stages.time("cache read", [&] { return read_cache(scan.cache_path, key, stamp, head, scan.cache_note); });
  if (cached) {
    scan.lod = std::move(*cached);
    scan.points = head.points;
    scan.dropped = head.dropped;
    scan.placement = head.placement;
    scan.color = head.color;
    scan.from_cache = true;
    return scan;
  }

  // Pass 1: the bounds in file coordinates (turned up), and whether the colour varies.
  const Axis up = o.policy.up.value_or(Axis::Y);  // PLY's
  std::array<double, 3> lo{}, hi{};
  lo.fill(std::numeric_limits<double>::infinity());
  hi.fill(-std::numeric_limits<double>::infinity());
  bool has_color = true, varies = false;
  std::optional<Rgba8> first_color;
  std::size_t total = 0, done = 0;
  const auto report = [&](const char* pass, const PointCloud& b) {
    done += b.size() + b.dropped;
    if (o.progress) o.progress(pass, done, total);
  };
  PX_RETURN_IF_ERROR(scan.stages.time("bounds", [&] {
    return read_ply_blocks(path, o.block_points, [&](PointCloud& b) {
      orient_up(b, up);
      scan.points += b.size();
      scan.dropped += b.dropped;
      has_color = has_color && b.has_file_color;
      if (has_color && !varies)
        for (const Rgba8 c : b.color) {
          if (!first_color) first_color = c;
          if ((c & 0xffffff) != (*first_color & 0xffffff)) { varies = true; break; }
        }
      if (b.size() > 0) {
        const Bounds bb = bounds(b);
        for (int k = 0; k < 3; ++k) {
          lo[k] = std::min(lo[k], b.origin[k] + double(bb.min[k]));
          hi[k] = std::max(hi[k], b.origin[k] + double(bb.max[k]));
        }
      }
      report("bounds", b);
      return ok_status();
    }, &total);
  }));
  if (scan.points == 0) return Status::error(path + ": all " + std::to_string(scan.dropped) + " points have NaN or infinite coordinates");
  if (!has_color || !varies)
    return Status::error(path + ": the out-of-core level of detail is coloured by the file's own colour (rgb), and its "
                         "colour is " + std::string(has_color ? "constant" : "missing") + "; render it in memory");
  scan.color = ColorUse{ColorMode::Rgb, up};
  scan.placement = compute_placement(lo, hi, d, o.fit);
  Bounds placed;
  for (int k = 0; k < 3; ++k) {
    placed.min[k] = float((lo[k] - scan.placement.centre[k]) * scan.placement.scale);
    placed.max[k] = float((hi[k] - scan.placement.centre[k]) * scan.placement.scale);
  }
  const float finest = finest_useful_cell(double(placed.max[2]), d, o.tolerance_px);
  StreamingLodBuilder builder(placed, finest, true);

  // Passes 2 and 3: the cells' fronts and counts, then their sums, the blocks placed again.
  const auto pass = [&](const char* name, bool sums) {
    done = 0;
    return scan.stages.time(name, [&] {
      return read_ply_blocks(path, o.block_points, [&](PointCloud& b) {
        orient_up(b, up);
        apply_placement(b, scan.placement);
        if (sums) builder.add_sums(b);
        else builder.add_fronts(b);
        report(name, b);
        return ok_status();
      });
    });
  };
  PX_RETURN_IF_ERROR(pass("cells", false));
  // lod_view.h needs_point_radii's rule, over cells 8 x the finest: sampled more sparsely
  // than that, views would splat the points themselves, which need radii of their own.
  const double coarse = 8.0 * builder.finest_cell();
  const double spacing = spacing_of_occupancy(coarse, double(builder.points()) / double(builder.cells(3)));
  if (spacing > kSparseSpacing * finest)
    return Status::error(path + ": sampled too sparsely for a level of detail at this display (spacing " +
                         std::to_string(spacing / finest).substr(0, 4) + " finest cells): its views show the points "
                         "themselves; render it in memory");
  PX_RETURN_IF_ERROR(pass("sums", true));
  scan.lod = builder.finish();
  head.stamp = stamp;
  head.placement = scan.placement;
  head.color = scan.color;
  head.points = scan.points;
  head.dropped = scan.dropped;
  PX_RETURN_IF_ERROR(scan.stages.time("cache write", [&]() -> Status {
    std::filesystem::create_directories(o.cache_dir, ec);
    if (ec || !std::filesystem::is_directory(o.cache_dir))
      return Status::error(o.cache_dir + ": cannot create the level-of-detail cache folder" + (ec ? ": " + ec.message() : std::string()));
    return write_cache(scan.cache_path, key, head, scan.lod);
  }));
  return scan;
}

}  // namespace px
