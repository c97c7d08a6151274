// LASzip's layered chunked compression (compressor 3) with items v3 and v4, point formats 6-8
// (design/specification.rst, "LASzip for LAS 1.4"). A chunk is
//   its first record raw;
//   the point count (uint32);
//   the byte size of each layer (uint32 each): POINT14's nine (channel, returns and XY; Z;
//     classification; flags; intensity; scan angle; user data; point source ID; GPS time),
//     RGB14's one or RGBNIR14's two, BYTE14's one a byte;
//   the layers, each its own arithmetic-coded stream.
// A layer of 0 bytes means the field does not change in the chunk. Predictions are per
// scanner channel (up to four contexts); the first point of a channel predicts from the
// previous point of any channel.
//
// v3 and v4 differ in one place only: when RGB, NIR or extra bytes switch to a channel that
// has been seen before in the chunk, v3 keeps predicting from (and updating) the last values
// of the previous channel; v4 uses the channel's own.
#include <cstring>
#include <memory>
#include <vector>

#include "io/laz_codec.h"
#include "io/laz_internal.h"
#include "io/laz_items.h"

namespace px::laz {
namespace {

using Point14Channel = Point14Context<IntegerDecoder, GpsTimeState>;

struct Point14 {
  static constexpr std::uint32_t kCodeFull = 511;  // multipliers 0-510, new sequence, 512-514: switch
  Point14Channel ch[4];
  std::uint32_t current = 0;
  ArithmeticDecoder dec[kPointLayers];
  bool has[kPointLayers] = {};

  void decode_gps(Point14Channel& c) {
    ArithmeticDecoder& d = dec[kGps];
    GpsTimeState& s = c.gps;
    for (;;) {
      if (s.delta[s.last] == 0) {
        const std::uint32_t multi = d.decode_symbol(s.zero);
        if (multi == 0) {
          s.first_delta(d);
        } else if (multi == 1) {
          s.new_sequence(d);
        } else {
          s.last = (s.last + multi - 1) & 3;
          if (!d.overrun()) continue;  // a corrupt stream could switch forever
        }
      } else {
        const std::uint32_t multi = d.decode_symbol(s.multi);
        if (multi == 1) {
          s.next_delta(d);
        } else if (multi < kCodeFull) {
          s.add_multiple(d, multi);
        } else if (multi == kCodeFull) {
          s.new_sequence(d);
        } else {
          s.last = (s.last + multi - kCodeFull) & 3;
          if (!d.overrun()) continue;
        }
      }
      break;
    }
    c.last.gps = s.time[s.last];
  }

  // Decodes the next record's POINT14 into out; returns the context the other items use:
  // the new scanner channel when the record switches channel, else 0. (LASzip's point reader
  // passes the items a context that only POINT14's switch sets and that starts at 0 for every
  // record, LASzip issue 74; every writer, laz-perf included, codes the other items so.)
  std::uint32_t decode(Arena& a, std::uint8_t* out) {
    ArithmeticDecoder& xy = dec[kXY];
    Point14Channel* c = &ch[current];
    const Fields& prev = c->last;
    const std::uint32_t lpr =
        (prev.ret == 1) | (std::uint32_t(prev.ret >= prev.count) << 1) | (std::uint32_t(prev.gps_changed) << 2);
    const std::uint32_t cv = xy.decode_symbol(c->changed[lpr]);
    std::uint32_t context = 0;
    if (cv & 64) {
      const std::uint32_t next = (current + xy.decode_symbol(c->channel_model) + 1) & 3;
      if (!ch[next].used) ch[next].init(c->last, a);
      current = context = next;
      c = &ch[current];
      c->last.channel = std::uint8_t(next);
    }
    Fields& f = c->last;
    const bool gps_changed = cv & 16;
    std::uint32_t n = f.count, r = f.ret;
    if (cv & 4) {
      SymbolModel& m = c->count_model[n];
      if (!m.ready()) m.init(16, a);
      n = xy.decode_symbol(m);
      f.count = std::uint8_t(n);
    }
    switch (cv & 3) {
      case 1:
        r = (r + 1) & 15;
        break;
      case 2:
        r = (r + 15) & 15;
        break;
      case 3:
        if (gps_changed) {
          SymbolModel& m = c->return_model[r];
          if (!m.ready()) m.init(16, a);
          r = xy.decode_symbol(m);
        } else {
          r = (r + xy.decode_symbol(c->return_gps_same) + 2) & 15;
        }
        break;
      default:
        break;
    }
    f.ret = std::uint8_t(r);
    const std::uint32_t m = kReturnMap6[n][r], l = level8(n, r);
    const std::uint32_t cpr = (r == 1 ? 2u : 0u) + (r >= n ? 1u : 0u);  // 3 single, 2 first, 1 last, 0 intermediate
    const std::uint32_t ctx = (m << 1) | std::uint32_t(gps_changed), single = n == 1;

    std::int32_t diff = c->ic_dx.decode(xy, c->dx_median[ctx].get(), single);
    f.x = std::int32_t(std::uint32_t(f.x) + std::uint32_t(diff));
    c->dx_median[ctx].add(diff);
    std::uint32_t k = c->ic_dx.k();
    diff = c->ic_dy.decode(xy, c->dy_median[ctx].get(), single + (k < 20 ? k & ~1u : 20));
    f.y = std::int32_t(std::uint32_t(f.y) + std::uint32_t(diff));
    c->dy_median[ctx].add(diff);

    if (has[kZ]) {
      k = (c->ic_dx.k() + c->ic_dy.k()) / 2;
      f.z = c->ic_z.decode(dec[kZ], c->last_z[l], single + (k < 18 ? k & ~1u : 18));
      c->last_z[l] = f.z;
    }
    if (has[kClass]) {
      SymbolModel& cm = c->class_model[((f.classification & 31) << 1) + (cpr == 3 ? 1 : 0)];
      if (!cm.ready()) cm.init(256, a);
      f.classification = std::uint8_t(dec[kClass].decode_symbol(cm));
    }
    if (has[kFlags]) {
      SymbolModel& fm = c->flag_model[(f.edge << 5) | (f.direction << 4) | f.class_flags];
      if (!fm.ready()) fm.init(64, a);
      const std::uint32_t flags = dec[kFlags].decode_symbol(fm);
      f.edge = (flags >> 5) & 1;
      f.direction = (flags >> 4) & 1;
      f.class_flags = flags & 15;
    }
    if (has[kIntensity]) {
      const std::uint32_t at = (cpr << 1) | std::uint32_t(gps_changed);
      f.intensity = std::uint16_t(c->ic_intensity.decode(dec[kIntensity], c->last_intensity[at], cpr));
      c->last_intensity[at] = f.intensity;
    }
    if (has[kAngle] && (cv & 8)) f.angle = std::int16_t(c->ic_angle.decode(dec[kAngle], f.angle, std::uint32_t(gps_changed)));
    if (has[kUser]) {
      SymbolModel& um = c->user_model[f.user / 4];
      if (!um.ready()) um.init(256, a);
      f.user = std::uint8_t(dec[kUser].decode_symbol(um));
    }
    if (has[kSource] && (cv & 32)) f.source = std::uint16_t(c->ic_source.decode(dec[kSource], f.source, 0));
    if (has[kGps] && gps_changed) decode_gps(*c);
    f.write(out);
    f.gps_changed = gps_changed;
    return context;
  }
};

// What RGB14, RGBNIR14 and BYTE14 share: per-channel last values and the v3/v4 rule for
// which last values a context switch predicts from.
template <typename Channel>
struct ChannelSwitch {
  Channel ch[4];
  std::uint32_t current = 0;
  // The context for a record of channel `context`; `last` is where its last values are.
  template <bool kV4, typename Init>
  Channel& enter(std::uint32_t context, decltype(Channel::last)*& last, Init&& init) {
    return switch_channel(ch, current, context, kV4, last, init);
  }
};

using ColorChannel = ColorContext;

// RGB14 (6 bytes) or RGBNIR14 (8 bytes).
template <bool kNir>
struct Color14 : ChannelSwitch<ColorChannel> {
  ArithmeticDecoder rgb_dec, nir_dec;
  bool has_rgb = false, has_nir = false;

  static void make(ColorChannel& c, const std::uint16_t (&from)[4], Arena& a) { c.init(from, kNir, a); }

  template <bool kV4>
  void decode(std::uint32_t context, Arena& a, std::uint8_t* out) {
    std::uint16_t(*last)[4];
    ColorChannel& c =
        enter<kV4>(context, last, [&](ColorChannel& fresh, const std::uint16_t(&from)[4]) { make(fresh, from, a); });
    std::uint16_t v[4];
    if (has_rgb) {
      decode_rgb(rgb_dec, c.rgb, *last, v);
      std::memcpy(*last, v, 6);
    } else {
      std::memcpy(v, *last, 6);
    }
    if (kNir) {
      if (has_nir) {
        const std::uint32_t sym = nir_dec.decode_symbol(c.nir_used);
        const std::uint16_t l = (*last)[3];
        std::uint32_t nir = (sym & 1) ? fold8(std::int32_t(nir_dec.decode_symbol(c.nir_diff[0])) + (l & 255)) : (l & 255);
        nir |=
            (sym & 2) ? std::uint32_t(fold8(std::int32_t(nir_dec.decode_symbol(c.nir_diff[1])) + (l >> 8))) << 8 : (l & 0xFF00);
        v[3] = std::uint16_t(nir);
        (*last)[3] = v[3];
      } else {
        v[3] = (*last)[3];
      }
    }
    std::memcpy(out, v, kNir ? 8 : 6);
  }
};

struct ByteChannel {
  bool used = false;
  std::vector<std::uint8_t> last;
  std::vector<SymbolModel> models;
};

// BYTE14: each extra byte its own layer, the difference to the last point's byte.
struct Bytes14 : ChannelSwitch<ByteChannel> {
  std::size_t count = 0;
  std::vector<ArithmeticDecoder> dec;
  std::vector<char> has;

  void make(ByteChannel& c, const std::vector<std::uint8_t>& from, Arena& a) {
    c.last = from;
    c.models.assign(count, SymbolModel{});
    for (std::size_t i = 0; i < count; ++i)
      if (has[i]) c.models[i].init(256, a);
    c.used = true;
  }

  template <bool kV4>
  void decode(std::uint32_t context, Arena& a, std::uint8_t* out) {
    std::vector<std::uint8_t>* last;
    ByteChannel& c =
        enter<kV4>(context, last, [&](ByteChannel& fresh, const std::vector<std::uint8_t>& from) { make(fresh, from, a); });
    std::uint8_t* l = last->data();
    for (std::size_t i = 0; i < count; ++i) {
      if (has[i]) l[i] = std::uint8_t(l[i] + dec[i].decode_symbol(c.models[i]));
      out[i] = l[i];
    }
  }
};

struct State {
  Arena arena;
  Point14 point;
  Color14<false> rgb;
  Color14<true> rgbnir;
  Bytes14 bytes;
};

template <int kColor, bool kBytes, bool kV4>
void decode_records(State& s, std::uint8_t* out, std::uint64_t points, std::size_t stride) {
  constexpr std::size_t kBytesAt = 30 + (kColor == 0 ? 0 : kColor == 1 ? 6 : 8);
  for (std::uint64_t i = 1; i < points; ++i) {
    if ((i & 1023) == 0 && s.point.dec[kXY].overrun()) return;  // corrupt: stop early (the caller reports it)
    std::uint8_t* rec = out + i * stride;
    const std::uint32_t context = s.point.decode(s.arena, rec);
    if constexpr (kColor == 1) s.rgb.decode<kV4>(context, s.arena, rec + 30);
    if constexpr (kColor == 2) s.rgbnir.decode<kV4>(context, s.arena, rec + 30);
    if constexpr (kBytes) s.bytes.decode<kV4>(context, s.arena, rec + kBytesAt);
  }
}

}  // namespace

Status decode_layered(const RecordLayout& layout, const ChunkInput& chunk, std::uint8_t* out, const std::string& name) {
  const std::size_t R = layout.record_length;
  if (chunk.points == 0) return ok_status();
  const std::size_t layers = kPointLayers + std::size_t(layout.color) + layout.extra;
  const std::size_t head = R + 4 + 4 * layers;
  if (chunk.bytes < head)
    return chunk_error(name, chunk.offset,
                       "chunk of " + std::to_string(chunk.bytes) + " bytes is shorter than its first record and " +
                           std::to_string(layers) + " layer sizes (" + std::to_string(head) + " bytes; truncated?)");
  std::memcpy(out, chunk.data, R);
  const std::uint8_t* p = chunk.data + R;
  const std::uint32_t count = load_le<std::uint32_t>(p);
  if (count != chunk.points)
    return chunk_error(
        name, chunk.offset + R,
        "chunk says it holds " + std::to_string(count) + " points, the chunk table " + std::to_string(chunk.points));
  std::vector<std::uint32_t> sizes(layers);
  std::uint64_t total = 0;
  for (std::size_t i = 0; i < layers; ++i) total += sizes[i] = load_le<std::uint32_t>(p + 4 + 4 * i);
  if (total > chunk.bytes - head)
    return chunk_error(name, chunk.offset + R + 4,
                       "layer sizes add up to " + std::to_string(total) + " bytes but the chunk has " +
                           std::to_string(chunk.bytes - head) + " after them (truncated or corrupt)");
  if (chunk.points == 1) return ok_status();

  auto s = std::make_unique<State>();
  const std::uint8_t* layer = chunk.data + head;
  auto start = [&](ArithmeticDecoder& d, std::size_t i) {
    if (sizes[i]) d.init(layer, layer + sizes[i]);
    layer += sizes[i];
    return sizes[i] != 0;
  };
  Point14& pt = s->point;
  for (std::size_t i = 0; i < kPointLayers; ++i) pt.has[i] = start(pt.dec[i], i);
  if (!pt.has[kXY])
    return chunk_error(name, chunk.offset + R + 4,
                       "the chunk's XY layer is empty but it holds " + std::to_string(chunk.points) + " points");
  Fields first;
  first.read(chunk.data);
  pt.current = first.channel;
  pt.ch[pt.current].init(first, s->arena);
  std::size_t at = kPointLayers;
  const std::uint8_t* raw = chunk.data + 30;
  auto start_color = [&](auto& color) {
    color.has_rgb = start(color.rgb_dec, at++);
    if (layout.color == 2) color.has_nir = start(color.nir_dec, at++);
    std::uint16_t from[4] = {0, 0, 0, 0};
    std::memcpy(from, raw, layout.color == 2 ? 8 : 6);
    color.current = first.channel;
    color.make(color.ch[color.current], from, s->arena);
  };
  if (layout.color == 1) start_color(s->rgb);
  if (layout.color == 2) start_color(s->rgbnir);
  if (layout.extra) {
    Bytes14& b = s->bytes;
    b.count = layout.extra;
    b.dec.resize(b.count);
    b.has.resize(b.count);
    for (std::size_t i = 0; i < b.count; ++i) b.has[i] = start(b.dec[i], at++);
    b.current = first.channel;
    const std::uint8_t* eb = chunk.data + 30 + (layout.color == 0 ? 0 : layout.color == 1 ? 6 : 8);
    b.make(b.ch[b.current], std::vector<std::uint8_t>(eb, eb + b.count), s->arena);
  }

  // One loop per item combination, chosen once a chunk.
  using Loop = void (*)(State&, std::uint8_t*, std::uint64_t, std::size_t);
  static constexpr Loop kLoops[2][6] = {
      {decode_records<0, false, false>, decode_records<0, true, false>, decode_records<1, false, false>,
       decode_records<1, true, false>, decode_records<2, false, false>, decode_records<2, true, false>},
      {decode_records<0, false, true>, decode_records<0, true, true>, decode_records<1, false, true>,
       decode_records<1, true, true>, decode_records<2, false, true>, decode_records<2, true, true>}};
  kLoops[layout.v4][layout.color * 2 + (layout.extra ? 1 : 0)](*s, out, chunk.points, R);

  // Every layer's decoder must have stayed within its bytes.
  const std::uint8_t* lp = chunk.data + head;
  auto overran = [&](const ArithmeticDecoder& d, bool used, std::size_t i) -> Status {
    const std::uint64_t begin = chunk.offset + std::uint64_t(lp - chunk.data);
    lp += sizes[i];
    if (used && d.overrun())
      return chunk_error(name, begin + sizes[i],
                         "layer " + std::to_string(i) + " of the chunk at byte " + std::to_string(chunk.offset) + " (" +
                             std::to_string(sizes[i]) + " bytes from byte " + std::to_string(begin) + ") ends before its " +
                             std::to_string(chunk.points) + " points are decoded (truncated or corrupt)");
    return ok_status();
  };
  for (std::size_t i = 0; i < kPointLayers; ++i) PX_RETURN_IF_ERROR(overran(pt.dec[i], pt.has[i], i));
  at = kPointLayers;
  auto color_overran = [&](auto& color) -> Status {
    PX_RETURN_IF_ERROR(overran(color.rgb_dec, color.has_rgb, at));
    ++at;
    if (layout.color == 2) {
      PX_RETURN_IF_ERROR(overran(color.nir_dec, color.has_nir, at));
      ++at;
    }
    return ok_status();
  };
  if (layout.color == 1) PX_RETURN_IF_ERROR(color_overran(s->rgb));
  if (layout.color == 2) PX_RETURN_IF_ERROR(color_overran(s->rgbnir));
  for (std::size_t i = 0; i < layout.extra; ++i, ++at) PX_RETURN_IF_ERROR(overran(s->bytes.dec[i], s->bytes.has[i] != 0, at));
  return ok_status();
}

}  // namespace px::laz
