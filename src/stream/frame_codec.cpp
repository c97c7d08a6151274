#include "stream/frame_codec.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstring>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include <zstd.h>

#include "io/draco.h"
#include "lod/lod.h"

namespace px {
namespace {

constexpr int kGrid = 16;                  // split_frame's cells a side: the level of detail's chunks (lod.h kChunkDepth)
constexpr std::size_t kZstdFixedBytes = 32;  // the zstd payload's fields before the zstd frame
constexpr std::size_t kMinRawBytesPerPoint = 7, kMaxRawBytesPerPoint = 19;  // 3 varints of 1..5 bytes, 4 bytes

void put_f32(char* p, float v) { put_le(p, std::bit_cast<std::uint32_t>(v), 4); }
float get_f32(const char* p) { return std::bit_cast<float>(std::uint32_t(get_le(p, 4))); }

// Morton code of a cell of the kGrid^3 grid (4 bits an axis).
std::uint32_t morton_cell(std::uint32_t x, std::uint32_t y, std::uint32_t z) {
  std::uint32_t m = 0;
  for (int b = 0; b < 4; ++b)
    m |= (((x >> b) & 1u) << (3 * b)) | (((y >> b) & 1u) << (3 * b + 1)) | (((z >> b) & 1u) << (3 * b + 2));
  return m;
}

// Points [begin, end) of `from` as a cloud of their own (offsets from `from`'s origin, origin 0).
PointCloud slice(const PointCloud& from, std::size_t begin, std::size_t end) {
  PointCloud c;
  c.x.assign(from.x.begin() + std::ptrdiff_t(begin), from.x.begin() + std::ptrdiff_t(end));
  c.y.assign(from.y.begin() + std::ptrdiff_t(begin), from.y.begin() + std::ptrdiff_t(end));
  c.z.assign(from.z.begin() + std::ptrdiff_t(begin), from.z.begin() + std::ptrdiff_t(end));
  c.color.assign(from.color.begin() + std::ptrdiff_t(begin), from.color.begin() + std::ptrdiff_t(end));
  c.radius.assign(from.radius.begin() + std::ptrdiff_t(begin), from.radius.begin() + std::ptrdiff_t(end));
  c.has_file_color = true;
  return c;
}

// --- The zstd codec (the layout: frame_codec.h) ---

struct ZstdContexts {
  struct FreeC {
    void operator()(ZSTD_CCtx* c) const { ZSTD_freeCCtx(c); }
  };
  struct FreeD {
    void operator()(ZSTD_DCtx* d) const { ZSTD_freeDCtx(d); }
  };
  std::unique_ptr<ZSTD_CCtx, FreeC> c{ZSTD_createCCtx()};
  std::unique_ptr<ZSTD_DCtx, FreeD> d{ZSTD_createDCtx()};
};
ZstdContexts& zstd_contexts() {
  thread_local ZstdContexts z;  // one a thread: the chunks' encoders and decoders run on TBB's
  return z;
}

std::uint32_t zigzag(std::int64_t d) { return std::uint32_t((d << 1) ^ (d >> 63)); }
std::int64_t unzigzag(std::uint32_t u) { return std::int64_t(u >> 1) ^ -std::int64_t(u & 1); }

// The least and greatest of p[0, n) (n > 0), 16 lanes at a time: a loop the compiler
// vectorises (core's bounds do the same), where a running std::min and std::max went through
// the stack a point. Radii are finite, so the order of the comparisons is free.
void min_max(const float* p, std::size_t n, float& lo, float& hi) {
  constexpr std::size_t kLanes = 16;
  std::array<float, kLanes> l, h;
  l.fill(p[0]), h.fill(p[0]);
  const std::size_t whole = n - n % kLanes;
  for (std::size_t i = 0; i < whole; i += kLanes)
    for (std::size_t k = 0; k < kLanes; ++k) {
      l[k] = p[i + k] < l[k] ? p[i + k] : l[k];
      h[k] = p[i + k] > h[k] ? p[i + k] : h[k];
    }
  for (std::size_t i = whole; i < n; ++i) l[0] = std::min(l[0], p[i]), h[0] = std::max(h[0], p[i]);
  lo = *std::min_element(l.begin(), l.end());
  hi = *std::max_element(h.begin(), h.end());
}

// Into `out` (resized; its memory and this thread's scratch kept from chunk to chunk); b: the
// points' bounds, rmin and rmax their radii's. The error's message is zstd's; the caller
// names the chunk.
Status encode_zstd(const PointCloud& frame, std::size_t begin, std::size_t end, const Bounds& b, float rmin, float rmax,
                   double frame_step, const FrameEncoding& e, std::vector<char>& out) {
  const std::size_t n = end - begin;
  const double step = double(float(frame_step));  // as the decoder reads it
  const int rlevels = (1 << e.radius_bits) - 1;
  const float rstep = rmax > rmin ? (rmax - rmin) / float(rlevels) : 0.0f;
  // Written through a pointer into room for the longest (5-byte varints): the encoder's own
  // time was most of a chunk's before (std::llround and a push_back a byte, measured by perf).
  // A varint's loop branches on its length: most are 1 byte, and the branches predicted (a
  // varint made without a branch, 8 bytes written, measured slower).
  thread_local std::vector<char> raw;
  if (raw.size() < kMaxRawBytesPerPoint * n) raw.resize(kMaxRawBytesPerPoint * n);  // only grown: not zeroed a chunk
  char* w = raw.data();
  const double inverse = 1.0 / step;
  const std::array<const std::vector<float>*, 3> axes = {&frame.x, &frame.y, &frame.z};
  for (std::size_t a = 0; a < 3; ++a) {
    const float* v = axes[a]->data();
    const double lo = b.min[a];
    std::int64_t last = 0;
    for (std::size_t i = begin; i < end; ++i) {
      const std::int64_t q = std::int64_t((double(v[i]) - lo) * inverse + 0.5);  // v >= lo: rounds to nearest
      std::uint32_t u = zigzag(q - last);
      while (u >= 0x80) {
        *w++ = char(std::uint8_t(u | 0x80));
        u >>= 7;
      }
      *w++ = char(std::uint8_t(u));
      last = q;
    }
  }
  const std::size_t planes = std::size_t(w - raw.data());  // at most 15 bytes a point: the planes below fit
  auto* r = reinterpret_cast<std::uint8_t*>(raw.data() + planes);
  const float rinverse = rstep > 0 ? 1.0f / rstep : 0.0f;
  const Rgba8* c = frame.color.data() + begin;
  const float* radius = frame.radius.data() + begin;
  // Each plane its own loop, each byte the difference from the point before (mod 256).
  for (std::size_t i = 0; i < n; ++i) r[i] = std::uint8_t(red(c[i]) - (i ? red(c[i - 1]) : 0));
  for (std::size_t i = 0; i < n; ++i) r[n + i] = std::uint8_t(green(c[i]) - (i ? green(c[i - 1]) : 0));
  for (std::size_t i = 0; i < n; ++i) r[2 * n + i] = std::uint8_t(blue(c[i]) - (i ? blue(c[i - 1]) : 0));
  std::uint8_t* rq = r + 3 * n;  // the radii quantised first, then their differences, in place backwards
  for (std::size_t i = 0; i < n; ++i) rq[i] = std::uint8_t(std::min(float(rlevels), (radius[i] - rmin) * rinverse + 0.5f));
  for (std::size_t i = n; i-- > 1;) rq[i] = std::uint8_t(rq[i] - rq[i - 1]);
  const std::size_t raw_size = planes + 4 * n;
  // zstd's frame into this thread's room for the longest, kept from chunk to chunk (resizing
  // the payload to the bound zeroed ten times and more the bytes it then held, a chunk), then
  // copied behind the payload's fields.
  thread_local std::vector<char> zstd_frame;
  const std::size_t bound = ZSTD_compressBound(raw_size);
  if (zstd_frame.size() < bound) zstd_frame.resize(bound);
  ZstdContexts& z = zstd_contexts();
  const std::size_t packed = ZSTD_compressCCtx(z.c.get(), zstd_frame.data(), bound, raw.data(), raw_size, e.zstd_level);
  if (ZSTD_isError(packed)) return Status::error(std::string("zstd: ") + ZSTD_getErrorName(packed));
  // Zero bytes after a frame that compressed beyond a payload's declared density (a chunk of
  // identical points), so that the message's own bound on points a byte holds.
  const std::size_t size = kZstdFixedBytes + packed, least = (n + kMaxPointsPerPayloadByte - 1) / kMaxPointsPerPayloadByte;
  out.resize(std::max(size, least));
  char* p = out.data();
  for (std::size_t a = 0; a < 3; ++a) put_f32(p + 4 * a, b.min[a]);
  put_f32(p + 12, float(step));
  put_f32(p + 16, rmin);
  put_f32(p + 20, rstep);
  put_le(p + 24, raw_size, 4);
  put_le(p + 28, packed, 4);
  std::memcpy(p + kZstdFixedBytes, zstd_frame.data(), packed);
  std::fill(out.begin() + std::ptrdiff_t(size), out.end(), char(0));
  return ok_status();
}

// Decodes into points [at, at + n) of `out`, offsets from the frame's origin.
Status decode_zstd(std::span<const char> payload, std::size_t n, PointCloud& out, std::size_t at, const std::string& name) {
  const auto bad = [&](const std::string& what) { return Status::error(name + ": zstd payload: " + what); };
  if (payload.size() < kZstdFixedBytes) return bad(std::to_string(payload.size()) + " bytes, shorter than its 32-byte header");
  const char* p = payload.data();
  std::array<float, 3> lo;
  for (std::size_t a = 0; a < 3; ++a) lo[a] = get_f32(p + 4 * a);
  const float step = get_f32(p + 12), rmin = get_f32(p + 16), rstep = get_f32(p + 20);
  const std::size_t raw_bytes = get_le(p + 24, 4), packed = get_le(p + 28, 4);
  // A quantised coordinate is below 2^31 (30 bits over the frame and the chunk's place in it):
  // its position must stay finite as a float, as must the largest radius.
  constexpr double kMaxSteps = 2147483648.0;
  for (const float l : lo)
    if (!std::isfinite(l) || std::abs(double(l)) + kMaxSteps * double(step) > 1e30) return bad("chunk_min or step out of range");
  if (!(step > 0) || !std::isfinite(step)) return bad("step not positive");
  if (!(rmin >= 0) || !(rstep >= 0) || !(double(rmin) + 255.0 * double(rstep) < 1e30)) return bad("radius range out of range");
  if (raw_bytes < kMinRawBytesPerPoint * n || raw_bytes > kMaxRawBytesPerPoint * n)
    return bad("raw_bytes " + std::to_string(raw_bytes) + " for " + std::to_string(n) + " points (7 to 19 a point)");
  if (packed > payload.size() - kZstdFixedBytes)
    return bad("zstd_bytes " + std::to_string(packed) + " but " + std::to_string(payload.size() - kZstdFixedBytes) + " follow");
  for (std::size_t i = kZstdFixedBytes + packed; i < payload.size(); ++i)
    if (payload[i] != 0) return bad("padding after the zstd frame not 0");
  const unsigned long long declared = ZSTD_getFrameContentSize(p + kZstdFixedBytes, packed);
  if (declared != raw_bytes) return bad("the zstd frame does not declare raw_bytes " + std::to_string(raw_bytes));
  // This thread's, kept from chunk to chunk (not allocated and zeroed a chunk).
  thread_local std::vector<char> scratch;
  if (scratch.size() < raw_bytes) scratch.resize(raw_bytes);
  const char* raw = scratch.data();
  ZstdContexts& z = zstd_contexts();
  const std::size_t got = ZSTD_decompressDCtx(z.d.get(), scratch.data(), raw_bytes, p + kZstdFixedBytes, packed);
  if (ZSTD_isError(got)) return bad(std::string("zstd: ") + ZSTD_getErrorName(got));
  if (got != raw_bytes) return bad("zstd gave " + std::to_string(got) + " bytes, not raw_bytes " + std::to_string(raw_bytes));
  const std::size_t planes = raw_bytes - 4 * n;
  std::size_t k = 0;
  const std::array<std::vector<float>*, 3> axes = {&out.x, &out.y, &out.z};
  for (std::size_t a = 0; a < 3; ++a) {
    float* v = axes[a]->data() + at;
    std::int64_t q = 0;
    for (std::size_t i = 0; i < n; ++i) {
      std::uint32_t u = 0;
      for (int shift = 0;; shift += 7) {
        if (k >= planes || shift > 28) return bad("a delta runs past its plane, or over 5 bytes");
        const std::uint8_t c = std::uint8_t(raw[k++]);
        u |= std::uint32_t(c & 0x7f) << shift;
        if (!(c & 0x80)) break;
      }
      q += unzigzag(u);
      if (q < 0 || double(q) >= kMaxSteps) return bad("a coordinate outside the chunk's range");
      v[i] = float(double(lo[a]) + double(q) * double(step));
    }
  }
  if (k != planes) return bad(std::to_string(planes - k) + " bytes left after the positions");
  const char* r = raw + planes;
  std::array<std::uint8_t, 4> last{0, 0, 0, 0};
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t c = 0; c < 4; ++c) last[c] = std::uint8_t(last[c] + std::uint8_t(r[c * n + i]));
    out.color[at + i] = pack_rgba(last[0], last[1], last[2]);
    out.radius[at + i] = rmin + float(last[3]) * rstep;
  }
  return ok_status();
}

// --- Draco chunks ---

StatusOr<std::vector<char>> encode_draco_chunk(const PointCloud& frame, std::size_t begin, std::size_t end, double step,
                                               const FrameEncoding& e, const std::string& name) {
  const PointCloud c = slice(frame, begin, end);
  const std::array<float, 3> ext = bounds(c).extent();
  const double range = std::max({double(ext[0]), double(ext[1]), double(ext[2])});
  DracoEncoding d;
  // Draco quantises over the chunk's own extent: the bits that make its step the frame's or finer.
  d.quant_bits = std::clamp(int(std::ceil(std::log2(range / step + 1.0))), 1, 30);
  d.speed = e.speed;
  d.radius = true;
  d.radius_bits = e.radius_bits;
  return encode_draco(c, d, name);
}

Status decode_draco_chunk(std::span<const char> payload, std::size_t n, PointCloud& out, std::size_t at, const std::string& name) {
  PX_ASSIGN_OR_RETURN(const PointCloud c, parse_draco(payload, name, n));
  if (c.size() != n || c.color.size() != n || c.radius.size() != n)
    return Status::error(name + ": decoded " + std::to_string(c.size()) + " points with colour and radius, header says " +
                         std::to_string(n));
  for (std::size_t i = 0; i < n; ++i) {
    out.x[at + i] = float(c.origin[0] + double(c.x[i]));
    out.y[at + i] = float(c.origin[1] + double(c.y[i]));
    out.z[at + i] = float(c.origin[2] + double(c.z[i]));
  }
  std::copy(c.color.begin(), c.color.end(), out.color.begin() + std::ptrdiff_t(at));
  std::copy(c.radius.begin(), c.radius.end(), out.radius.begin() + std::ptrdiff_t(at));
  return ok_status();
}

// The first error of a parallel loop.
class FirstError {
 public:
  void set(Status s) {
    if (s.ok() || failed_.exchange(true)) return;
    status_ = std::move(s);
  }
  Status get() const { return failed_.load() ? status_ : ok_status(); }
  bool failed() const { return failed_.load(); }

 private:
  std::atomic<bool> failed_{false};
  Status status_ = ok_status();
};

}  // namespace

double frame_step(const Bounds& b, int quant_bits) {
  const std::array<float, 3> e = b.extent();
  const double range = std::max({double(e[0]), double(e[1]), double(e[2])});
  const double step = range / double((std::uint64_t(1) << quant_bits) - 1);
  return step > 0 ? step : 1e-6;  // a frame of one point, or all in one place
}

StatusOr<std::vector<char>> encode_frame(const PointCloud& cloud, std::uint64_t sequence, const FrameEncoding& e) {
  if (cloud.size() > kMaxFramePoints)
    return Status::error("frame " + std::to_string(sequence) + ": " + std::to_string(cloud.size()) +
                         " points is over a frame's limit of " + std::to_string(kMaxFramePoints));
  DracoEncoding d;
  d.quant_bits = e.quant_bits;
  d.speed = e.speed;
  d.radius = true;
  d.radius_bits = e.radius_bits;
  PX_ASSIGN_OR_RETURN(const std::vector<char> payload, encode_draco(cloud, d, "frame " + std::to_string(sequence)));
  FrameHeader h;
  h.sequence = sequence;
  h.send_time_us = now_us();
  h.point_count = std::uint32_t(cloud.size());
  return make_frame_message(h, payload);
}

FrameChunks split_frame(const PointCloud& cloud, std::size_t chunk_points) {
  FrameChunks out;
  split_frame(cloud, chunk_points, out);
  return out;
}

void split_frame(const PointCloud& cloud, std::size_t chunk_points, FrameChunks& out) {
  const std::size_t n = cloud.size();
  PX_ASSERT(n > 0 && cloud.color.size() == n && cloud.radius.size() == n);
  const Bounds b = bounds_in_parallel(cloud);
  const std::array<float, 3> e = b.extent();
  const float side = std::max({e[0], e[1], e[2]});
  const float scale = side > 0 ? float(kGrid) / side : 0.0f;
  const auto cell_of = [&](float v, std::size_t a) {
    return std::uint32_t(std::clamp(int((v - b.min[a]) * scale), 0, kGrid - 1));
  };
  // A stable counting sort by cell, in blocks of points on every core: each block's cells
  // and its count of each cell, then (here) where each block's points of each cell go (the
  // cells' Morton order; in a cell, the blocks' order, then each block's), then each block
  // writes its points' places in the order (4 bytes a point), then the points are gathered
  // (moved by each block instead, 5 arrays written at up to 4,096 places a block, measured
  // slower). Every point in the order a serial sort puts it.
  // This thread's scratch, named by reference: a thread_local named inside the parallel
  // loops below would be each worker's own.
  constexpr std::size_t kCells = kGrid * kGrid * kGrid;
  struct Scratch {
    std::vector<std::uint16_t> cell;
    std::vector<std::uint32_t> start, order, at;  // at: each block's next place for each cell
  };
  thread_local Scratch scratch;
  std::vector<std::uint16_t>& cell = scratch.cell;
  std::vector<std::uint32_t>& start = scratch.start;
  std::vector<std::uint32_t>& order = scratch.order;
  std::vector<std::uint32_t>& at = scratch.at;
  // Two blocks a thread (the table of counts is 16 kB a block, and read across, cell by cell,
  // on one thread): any number gives the same order.
  const std::size_t blocks =
      std::clamp<std::size_t>(n / 65536, 1, 2 * std::size_t(std::max(1, tbb::this_task_arena::max_concurrency())));
  const std::size_t block_points = (n + blocks - 1) / blocks;
  cell.resize(n);
  at.assign(blocks * kCells, 0);
  tbb::parallel_for(std::size_t(0), blocks, [&](std::size_t k) {
    std::uint32_t* count = at.data() + k * kCells;
    const std::size_t begin = k * block_points, end = std::min(n, begin + block_points);
    for (std::size_t i = begin; i < end; ++i)  // a loop of its own: vectorised (with the count in it, not)
      cell[i] = std::uint16_t(morton_cell(cell_of(cloud.x[i], 0), cell_of(cloud.y[i], 1), cell_of(cloud.z[i], 2)));
    for (std::size_t i = begin; i < end; ++i) ++count[cell[i]];
  });
  start.resize(kCells + 1);
  std::uint32_t total = 0;
  for (std::size_t c = 0; c < kCells; ++c) {
    start[c] = total;
    for (std::size_t k = 0; k < blocks; ++k) {
      const std::uint32_t count = at[k * kCells + c];
      at[k * kCells + c] = total;
      total += count;
    }
  }
  start[kCells] = total;
  order.resize(n);
  tbb::parallel_for(std::size_t(0), blocks, [&](std::size_t k) {
    std::uint32_t* to = at.data() + k * kCells;
    for (std::size_t i = k * block_points, end = std::min(n, i + block_points); i < end; ++i) order[to[cell[i]]++] = std::uint32_t(i);
  });
  PointCloud& p = out.points;
  p.origin = cloud.origin;
  p.has_file_color = true;
  p.x.resize(n), p.y.resize(n), p.z.resize(n), p.color.resize(n), p.radius.resize(n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 16384), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t j = r.begin(); j < r.end(); ++j) {
      const std::uint32_t i = order[j];
      p.x[j] = cloud.x[i], p.y[j] = cloud.y[i], p.z[j] = cloud.z[i], p.color[j] = cloud.color[i], p.radius[j] = cloud.radius[i];
    }
  });
  // Runs of cells of about n / chunks points each, cut where a cell ends.
  const std::size_t chunks = std::clamp<std::size_t>((n + std::max<std::size_t>(chunk_points, 1) - 1) / std::max<std::size_t>(chunk_points, 1),
                                                     1, kMaxChunks);
  out.begin.assign(1, 0);
  for (std::size_t c = 1; c < start.size() - 1; ++c) {
    const std::size_t next = out.begin.size();  // the chunk being filled ends at or after next * n / chunks
    if (next < chunks && start[c] > out.begin.back() && start[c] < n && std::uint64_t(start[c]) * chunks >= std::uint64_t(next) * n)
      out.begin.push_back(start[c]);
  }
  out.begin.push_back(std::uint32_t(n));
}

Status encode_chunks(const FrameChunks& chunks, std::uint64_t sequence, const FrameEncoding& e, const ChunkSink& sink) {
  const PointCloud& p = chunks.points;
  const std::string name = "frame " + std::to_string(sequence);
  if (p.size() == 0 || p.size() > kMaxFramePoints)
    return Status::error(name + ": " + std::to_string(p.size()) + " points; a frame holds 1 to " + std::to_string(kMaxFramePoints));
  if (p.color.size() != p.size() || p.radius.size() != p.size())
    return Status::error(name + ": a frame needs colour and radius for every point");
  if (chunks.begin.empty() || chunks.begin.front() != 0 || chunks.begin.back() != p.size() ||
      !std::is_sorted(chunks.begin.begin(), chunks.begin.end()) ||
      std::adjacent_find(chunks.begin.begin(), chunks.begin.end()) != chunks.begin.end())
    return Status::error(name + ": chunks must be non-empty runs from 0 to the frame's points");
  if (chunks.size() == 0 || chunks.size() > kMaxChunks)
    return Status::error(name + ": " + std::to_string(chunks.size()) + " chunks; a frame has 1 to " + std::to_string(kMaxChunks));
  if (e.quant_bits < 1 || e.quant_bits > 30) return Status::error(name + ": quantization bits must be 1..30");
  if (e.radius_bits < 1 || e.radius_bits > 8) return Status::error(name + ": radius bits must be 1..8");
  FrameHeader frame;
  frame.version = kChunkVersion;
  frame.sequence = sequence;
  frame.chunk_count = std::uint16_t(chunks.size());
  frame.frame_points = std::uint32_t(p.size());
  frame.codec = e.codec;
  frame.origin = p.origin;
  // Each chunk's box first, the chunks in parallel, and the frame's their union: each point
  // looked at once (the calling thread's boxes, named here: inside the loops a thread_local
  // would be each worker's own; kept from frame to frame).
  thread_local std::vector<Bounds> chunk_boxes;
  std::vector<Bounds>& boxes = chunk_boxes;
  boxes.resize(chunks.size());
  tbb::parallel_for(std::size_t(0), chunks.size(), [&](std::size_t k) { boxes[k] = bounds(p, chunks.begin[k], chunks.begin[k + 1]); });
  frame.bounds = boxes[0];
  for (const Bounds& b : boxes)
    for (int a = 0; a < 3; ++a) {
      frame.bounds.min[a] = std::min(frame.bounds.min[a], b.min[a]);
      frame.bounds.max[a] = std::max(frame.bounds.max[a], b.max[a]);
    }
  std::int64_t send_time_us = 0;  // the frame's: when its first chunk goes out (set under `sending`)
  const double step = frame_step(frame.bounds, e.quant_bits);
  FirstError error;
  std::mutex sending;  // the sink is called by one encoder at a time
  tbb::parallel_for(std::size_t(0), chunks.size(), [&](std::size_t k) {
    if (error.failed()) return;
    const std::size_t begin = chunks.begin[k], end = chunks.begin[k + 1];
    const auto chunk = [&] { return name + " chunk " + std::to_string(k); };  // only for an error: a steady frame allocates nothing
    FrameHeader h = frame;
    h.chunk_index = std::uint16_t(k);
    h.point_count = std::uint32_t(end - begin);
    // The chunk's box and reach (version 3): its splats lie within its largest radius of its
    // points, which either codec moves by at most half the frame's step (Draco's chunks by
    // half their own, finer, step), so the step covers the rounding with room to spare.
    h.chunk_bounds = boxes[k];
    float rmin = 0, rmax = 0;
    min_max(p.radius.data() + begin, end - begin, rmin, rmax);
    h.chunk_reach = rmax + float(step);
    thread_local std::vector<char> payload, message;  // an encoder thread's, kept from chunk to chunk
    if (e.codec == PayloadCodec::Zstd) {
      if (Status s = encode_zstd(p, begin, end, boxes[k], rmin, rmax, step, e, payload); !s.ok())
        return error.set(Status::error(chunk() + ": " + s.message()));
    } else {
      StatusOr<std::vector<char>> d = encode_draco_chunk(p, begin, end, step, e, chunk());
      if (!d.ok()) return error.set(d.status());
      payload = std::move(d).value();
    }
    std::lock_guard lock(sending);
    if (error.failed()) return;
    if (send_time_us == 0) send_time_us = now_us();
    h.send_time_us = send_time_us;
    make_chunk_message(h, payload, message);
    error.set(sink(message));
  });
  return error.get();
}

StatusOr<FrameMessages> encode_chunks(const FrameChunks& chunks, std::uint64_t sequence, const FrameEncoding& e) {
  FrameMessages out(chunks.size());
  PX_RETURN_IF_ERROR(encode_chunks(chunks, sequence, e, [&](std::span<const char> m) {
    out[std::size_t(get_le(m.data() + 36, 2))].assign(m.begin(), m.end());  // in chunk order (chunk_index, at 36)
    return ok_status();
  }));
  return out;
}

namespace {

StatusOr<DecodedFrame> decode_messages(std::span<const std::span<const char>> messages, std::size_t max_payload_bytes,
                                       const ChunkFilter& keep) {
  if (messages.empty()) return Status::error("frame message: no messages");
  PX_ASSIGN_OR_RETURN(const FrameView first, parse_frame_message(messages.front(), max_payload_bytes));
  const FrameHeader& h = first.header;
  const std::string name = "frame " + std::to_string(h.sequence);
  if (h.version == kFrameVersion) {
    if (messages.size() != 1) return Status::error(name + ": a version 1 frame is one message, not " + std::to_string(messages.size()));
    PX_ASSIGN_OR_RETURN(PointCloud cloud, parse_draco(first.payload, name, h.point_count));
    if (cloud.size() + cloud.dropped != h.point_count)
      return Status::error(name + ": decoded " + std::to_string(cloud.size() + cloud.dropped) + " points, header says " +
                           std::to_string(h.point_count));
    DecodedFrame out;
    out.header = h;
    out.cloud = std::move(cloud);
    out.chunks_decoded = 1;
    return out;
  }
  if (messages.size() != h.chunk_count)
    return Status::error(name + ": " + std::to_string(messages.size()) + " of its " + std::to_string(h.chunk_count) + " chunks");
  // Every chunk checked, and against the first, before anything is decoded.
  std::vector<std::optional<FrameView>> views(h.chunk_count);
  std::size_t payload_bytes = 0;
  for (const std::span<const char> m : messages) {
    PX_ASSIGN_OR_RETURN(FrameView v, parse_frame_message(m, max_payload_bytes));
    const FrameHeader& c = v.header;
    if (c.version != h.version || c.sequence != h.sequence || c.send_time_us != h.send_time_us || c.chunk_count != h.chunk_count ||
        c.frame_points != h.frame_points || c.codec != h.codec || c.origin != h.origin || c.bounds.min != h.bounds.min ||
        c.bounds.max != h.bounds.max)
      return Status::error(name + ": chunk " + std::to_string(c.chunk_index) + " does not agree with the frame's other chunks");
    if (views[c.chunk_index]) return Status::error(name + ": chunk " + std::to_string(c.chunk_index) + " twice");
    payload_bytes += c.payload_bytes;
    if (payload_bytes > max_payload_bytes)
      return Status::error(name + ": its chunks' payloads are over the limit of " + std::to_string(max_payload_bytes) + " bytes");
    views[c.chunk_index] = v;
  }
  std::size_t held = 0;
  for (std::size_t k = 0; k < h.chunk_count; ++k) held += views[k]->header.point_count;
  if (held != h.frame_points)
    return Status::error(name + ": its chunks hold " + std::to_string(held) + " points, frame_points says " +
                         std::to_string(h.frame_points));
  // The chunks kept (all but those `keep` turns down, where they carry a box), packed.
  DecodedFrame out;
  std::vector<bool> decoded(h.chunk_count, true);
  std::vector<std::size_t> at(h.chunk_count + 1, 0);
  for (std::size_t k = 0; k < h.chunk_count; ++k) {
    const FrameHeader& c = views[k]->header;
    decoded[k] = !keep || !c.has_chunk_bounds() || keep(c);
    at[k + 1] = at[k] + (decoded[k] ? c.point_count : 0);
    if (decoded[k]) ++out.chunks_decoded;
    else ++out.chunks_skipped, out.points_skipped += c.point_count;
  }
  PointCloud cloud;
  cloud.origin = h.origin;
  cloud.has_file_color = true;
  const std::size_t n = at.back();
  cloud.x.resize(n), cloud.y.resize(n), cloud.z.resize(n), cloud.color.resize(n), cloud.radius.resize(n);
  FirstError error;
  tbb::parallel_for(std::size_t(0), std::size_t(h.chunk_count), [&](std::size_t k) {
    if (!decoded[k]) return;
    const std::string chunk = name + " chunk " + std::to_string(k);
    const std::size_t points = views[k]->header.point_count;
    error.set(h.codec == PayloadCodec::Zstd ? decode_zstd(views[k]->payload, points, cloud, at[k], chunk)
                                            : decode_draco_chunk(views[k]->payload, points, cloud, at[k], chunk));
  });
  PX_RETURN_IF_ERROR(error.get());
  out.header = h;
  out.cloud = std::move(cloud);
  out.header.point_count = h.frame_points;
  out.header.payload_bytes = std::uint32_t(std::min<std::size_t>(payload_bytes, 0xffffffffu));
  return out;
}

}  // namespace

Status decode_chunk(const FrameView& chunk, PointCloud& out, std::size_t at) {
  const FrameHeader& h = chunk.header;
  const std::string name = "frame " + std::to_string(h.sequence) + " chunk " + std::to_string(h.chunk_index);
  if (h.version != kChunkVersion && h.version != kChunkVersion2)
    return Status::error(name + ": not a chunk (version " + std::to_string(h.version) + ")");
  const std::size_t n = h.point_count;
  PX_ASSERT(at + n <= out.x.size() && at + n <= out.y.size() && at + n <= out.z.size() && at + n <= out.color.size() &&
            at + n <= out.radius.size());
  return h.codec == PayloadCodec::Zstd ? decode_zstd(chunk.payload, n, out, at, name) : decode_draco_chunk(chunk.payload, n, out, at, name);
}

StatusOr<PointCloud> decode_chunk(const FrameView& chunk) {
  PointCloud c;
  c.origin = chunk.header.origin;
  c.has_file_color = true;
  const std::size_t n = chunk.header.point_count;
  c.x.resize(n), c.y.resize(n), c.z.resize(n), c.color.resize(n), c.radius.resize(n);
  PX_RETURN_IF_ERROR(decode_chunk(chunk, c, 0));
  return c;
}

StatusOr<DecodedFrame> decode_frame(std::span<const std::vector<char>> messages, std::size_t max_payload_bytes,
                                    const ChunkFilter& keep) {
  std::vector<std::span<const char>> spans(messages.begin(), messages.end());
  return decode_messages(spans, max_payload_bytes, keep);
}

StatusOr<DecodedFrame> decode_frame(std::span<const char> message, std::size_t max_payload_bytes, const ChunkFilter& keep) {
  return decode_messages(std::span<const std::span<const char>>(&message, 1), max_payload_bytes, keep);
}

}  // namespace px
