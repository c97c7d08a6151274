// LASzip's point-wise chunked compression (compressor 2) with items v2, point formats 0-3:
// a chunk is its first record raw, then one arithmetic-coded stream that every item of every
// following record reads from in record order (POINT10, GPSTIME11, RGB12, BYTE).
#include <cstring>
#include <memory>

#include "io/laz_codec.h"
#include "io/laz_internal.h"
#include "io/laz_items.h"

namespace px::laz {
namespace {

// POINT10 (20 bytes: x, y, z, intensity, return bits, classification, scan angle rank, user
// data, point source ID). A symbol says which of the non-coordinate fields changed; x and y
// are predicted by the median of the last five differences of the same return context, z
// by the last z of the same return level.
struct Point10 : Point10State<IntegerDecoder> {
  std::uint16_t intensity = 0;

  void init(const std::uint8_t* raw, Arena& a) {
    Point10State::init(raw, a);
    intensity = 0;  // LASzip predicts the second point's intensity from 0, not from the first's
  }

  void decode(ArithmeticDecoder& d, Arena& a, std::uint8_t* out) {
    const std::uint32_t cv = d.decode_symbol(changed);
    if (cv & 32) {
      SymbolModel& m = bits_model[bits];
      if (!m.ready()) m.init(256, a);
      bits = std::uint8_t(d.decode_symbol(m));
    }
    const std::uint32_t r = bits & 7, n = (bits >> 3) & 7, m = kReturnMap[n][r], l = kReturnLevel[n][r];
    if (cv) {
      if (cv & 16) {
        intensity = std::uint16_t(ic_intensity.decode(d, last_intensity[m], m < 3 ? m : 3));
        last_intensity[m] = intensity;
      } else {
        intensity = last_intensity[m];
      }
      if (cv & 8) {
        SymbolModel& cm = class_model[classification];
        if (!cm.ready()) cm.init(256, a);
        classification = std::uint8_t(d.decode_symbol(cm));
      }
      if (cv & 4) angle = std::uint8_t(d.decode_symbol(angle_model[(bits >> 6) & 1]) + angle);
      if (cv & 2) {
        SymbolModel& um = user_model[user];
        if (!um.ready()) um.init(256, a);
        user = std::uint8_t(d.decode_symbol(um));
      }
      if (cv & 1) source = std::uint16_t(ic_source.decode(d, source, 0));
    }
    const std::uint32_t single = n == 1;
    std::int32_t diff = ic_dx.decode(d, dx_median[m].get(), single);
    x = std::int32_t(std::uint32_t(x) + std::uint32_t(diff));
    dx_median[m].add(diff);
    std::uint32_t k = ic_dx.k();
    diff = ic_dy.decode(d, dy_median[m].get(), single + (k < 20 ? k & ~1u : 20));
    y = std::int32_t(std::uint32_t(y) + std::uint32_t(diff));
    dy_median[m].add(diff);
    k = (ic_dx.k() + ic_dy.k()) / 2;
    z = ic_z.decode(d, last_z[l], single + (k < 18 ? k & ~1u : 18));
    last_z[l] = z;

    store_le(out, x);
    store_le(out + 4, y);
    store_le(out + 8, z);
    store_le(out + 12, intensity);
    out[14] = bits;
    out[15] = classification;
    out[16] = angle;
    out[17] = user;
    store_le(out + 18, source);
  }
};

// GPSTIME11 v2 (8 bytes): 516 multiplier symbols (511: unchanged, 512: new sequence, 513-515:
// switch to another sequence), 6 symbols after a zero delta (0: unchanged, 1: a delta, 2: new
// sequence, 3-5: switch).
struct GpsTime11 {
  static constexpr std::uint32_t kUnchanged = 511, kCodeFull = 512;
  GpsTimeState s;
  void init(const std::uint8_t* raw, Arena& a) { s.init(load_le<std::uint64_t>(raw), 516, 6, a); }
  void decode(ArithmeticDecoder& d, std::uint8_t* out) {
    for (;;) {
      if (s.delta[s.last] == 0) {
        const std::uint32_t multi = d.decode_symbol(s.zero);
        if (multi == 1) {
          s.first_delta(d);
        } else if (multi == 2) {
          s.new_sequence(d);
        } else if (multi > 2) {
          s.last = (s.last + multi - 2) & 3;
          if (!d.overrun()) continue;  // a corrupt stream could switch forever
        }
      } else {
        const std::uint32_t multi = d.decode_symbol(s.multi);
        if (multi == 1) {
          s.next_delta(d);
        } else if (multi < kUnchanged) {
          s.add_multiple(d, multi);
        } else if (multi == kCodeFull) {
          s.new_sequence(d);
        } else if (multi > kCodeFull) {
          s.last = (s.last + multi - kCodeFull) & 3;
          if (!d.overrun()) continue;
        }
      }
      break;
    }
    store_le(out, s.time[s.last]);
  }
};

// RGB12 v2 (6 bytes).
struct Rgb12 {
  std::uint16_t last[3] = {0, 0, 0};
  RgbModels models;
  void init(const std::uint8_t* raw, Arena& a) {
    std::memcpy(last, raw, 6);
    models.init(a);
  }
  void decode(ArithmeticDecoder& d, std::uint8_t* out) {
    std::uint16_t rgb[3];
    decode_rgb(d, models, last, rgb);
    std::memcpy(last, rgb, 6);
    std::memcpy(out, rgb, 6);
  }
};

// BYTE v2 (extra bytes): each byte the difference to the last point's, with its own model.
struct Bytes {
  std::size_t count = 0;
  std::uint8_t* last = nullptr;
  SymbolModel* models = nullptr;
  std::unique_ptr<std::uint8_t[]> last_store;
  std::unique_ptr<SymbolModel[]> model_store;
  void init(const std::uint8_t* raw, std::size_t n, Arena& a) {
    count = n;
    last_store = std::make_unique<std::uint8_t[]>(n);
    model_store = std::make_unique<SymbolModel[]>(n);
    last = last_store.get();
    models = model_store.get();
    std::memcpy(last, raw, n);
    for (std::size_t i = 0; i < n; ++i) models[i].init(256, a);
  }
  void decode(ArithmeticDecoder& d, std::uint8_t* out) {
    for (std::size_t i = 0; i < count; ++i) out[i] = last[i] = std::uint8_t(last[i] + d.decode_symbol(models[i]));
  }
};

struct State {
  Arena arena;
  Point10 point;
  GpsTime11 gps;
  Rgb12 rgb;
  Bytes bytes;
};

// The record loop, one instantiation per item combination: no dispatch per item per point.
template <bool kGps, bool kRgb, bool kBytes>
void decode_records(State& s, ArithmeticDecoder& d, std::uint8_t* out, std::uint64_t points, std::size_t stride) {
  constexpr std::size_t kRgbAt = kGps ? 28 : 20, kBytesAt = kRgbAt + (kRgb ? 6 : 0);
  for (std::uint64_t i = 1; i < points; ++i) {
    if ((i & 1023) == 0 && d.overrun()) return;  // corrupt: stop early (the caller reports it)
    std::uint8_t* rec = out + i * stride;
    s.point.decode(d, s.arena, rec);
    if constexpr (kGps) s.gps.decode(d, rec + 20);
    if constexpr (kRgb) s.rgb.decode(d, rec + kRgbAt);
    if constexpr (kBytes) s.bytes.decode(d, rec + kBytesAt);
  }
}

}  // namespace

Status decode_pointwise(const RecordLayout& layout, const ChunkInput& chunk, std::uint8_t* out, const std::string& name) {
  const std::size_t R = layout.record_length;
  if (chunk.points == 0) return ok_status();
  if (chunk.bytes < R)
    return chunk_error(name, chunk.offset,
                       "chunk of " + std::to_string(chunk.bytes) + " bytes is shorter than its first " + std::to_string(R) +
                           "-byte record (truncated?)");
  std::memcpy(out, chunk.data, R);  // the first record is stored raw
  if (chunk.points == 1) return ok_status();

  auto s = std::make_unique<State>();
  const std::uint8_t* raw = chunk.data;
  s->point.init(raw, s->arena);
  const std::size_t rgb_at = layout.gps ? 28 : 20, bytes_at = rgb_at + (layout.color ? 6 : 0);
  if (layout.gps) s->gps.init(raw + 20, s->arena);
  if (layout.color) s->rgb.init(raw + rgb_at, s->arena);
  if (layout.extra) s->bytes.init(raw + bytes_at, layout.extra, s->arena);

  ArithmeticDecoder d;
  d.init(chunk.data + R, chunk.data + chunk.bytes);
  // One loop per item combination, chosen once a chunk.
  using Loop = void (*)(State&, ArithmeticDecoder&, std::uint8_t*, std::uint64_t, std::size_t);
  static constexpr Loop kLoops[8] = {decode_records<false, false, false>, decode_records<false, false, true>,
                                     decode_records<false, true, false>,  decode_records<false, true, true>,
                                     decode_records<true, false, false>,  decode_records<true, false, true>,
                                     decode_records<true, true, false>,   decode_records<true, true, true>};
  kLoops[(layout.gps ? 4 : 0) | (layout.color ? 2 : 0) | (layout.extra ? 1 : 0)](*s, d, out, chunk.points, R);
  if (d.overrun())
    return chunk_error(name, chunk.offset + chunk.bytes,
                       "the compressed chunk at byte " + std::to_string(chunk.offset) + " ends before its " +
                           std::to_string(chunk.points) + " points are decoded (" + std::to_string(chunk.bytes) +
                           " bytes; truncated or corrupt)");
  return ok_status();
}

}  // namespace px::laz
