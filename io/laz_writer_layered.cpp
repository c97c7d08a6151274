// LASzip's layered encoder for point formats 6-8 (compressor 3, items v3 or v4): POINT14,
// RGB14, RGBNIR14 and BYTE14, each field group into its own layer. Each encoder mirrors its
// decoder in io/laz_layered.cpp (its channel contexts, the items' context LASzip passes, v3's
// and v4's last values on a channel switch), so that a round trip is exact. Every layer is
// written, even one whose field never changes in the chunk (LASzip writes those empty; both
// decode the same).
#include <cstring>
#include <memory>
#include <vector>

#include "io/laz_encoder.h"
#include "io/laz_internal.h"
#include "io/laz_items.h"

namespace px::laz {
namespace {

using Point14EncoderChannel = Point14Context<IntegerEncoder, GpsTimeEncoder>;

SymbolModel& lazy(SymbolModel& m, std::uint32_t symbols, Arena& a) {
  if (!m.ready()) m.init(symbols, a);
  return m;
}

struct Point14Encoder {
  Point14EncoderChannel ch[4];
  std::uint32_t current = 0;
  std::vector<std::uint8_t> bytes[kPointLayers];
  std::unique_ptr<ArithmeticEncoder> enc[kPointLayers];

  Point14Encoder() {
    for (std::size_t i = 0; i < kPointLayers; ++i) enc[i] = std::make_unique<ArithmeticEncoder>(bytes[i]);
  }

  // Encodes one record's POINT14; returns the context of the other items (the switched
  // channel, else 0, as the decoder gets it).
  std::uint32_t encode(const std::uint8_t* p, Arena& a) {
    Fields cur;
    cur.read(p);
    Point14EncoderChannel* c = &ch[current];
    const Fields& prev = c->last;
    const std::uint32_t lpr =
        (prev.ret == 1) | (std::uint32_t(prev.ret >= prev.count) << 1) | (std::uint32_t(prev.gps_changed) << 2);
    const std::uint32_t sc = cur.channel;
    const bool switched = sc != current;
    const Fields& ref = switched && ch[sc].used ? ch[sc].last : c->last;  // what the new context's last will be
    const bool gps_changed = cur.gps != ref.gps;
    std::uint32_t returns = 0;
    if (cur.ret == ref.ret) returns = 0;
    else if (cur.ret == ((ref.ret + 1) & 15)) returns = 1;
    else if (cur.ret == ((ref.ret + 15) & 15)) returns = 2;
    else returns = 3;
    const std::uint32_t cv = (std::uint32_t(switched) << 6) | (std::uint32_t(cur.source != ref.source) << 5) |
                             (std::uint32_t(gps_changed) << 4) | (std::uint32_t(cur.angle != ref.angle) << 3) |
                             (std::uint32_t(cur.count != ref.count) << 2) | returns;
    ArithmeticEncoder& xy = *enc[kXY];
    xy.encode_symbol(c->changed[lpr], cv);
    std::uint32_t context = 0;
    if (switched) {
      xy.encode_symbol(c->channel_model, (sc - current - 1) & 3);
      if (!ch[sc].used) ch[sc].init(c->last, a);
      current = context = sc;
      c = &ch[current];
      c->last.channel = std::uint8_t(sc);
    }
    Fields& f = c->last;
    if (cv & 4) xy.encode_symbol(lazy(c->count_model[f.count], 16, a), cur.count);
    f.count = cur.count;
    if (returns == 3) {
      if (gps_changed) xy.encode_symbol(lazy(c->return_model[f.ret], 16, a), cur.ret);
      else xy.encode_symbol(c->return_gps_same, (std::uint32_t(cur.ret) - f.ret - 2) & 15);
    }
    f.ret = cur.ret;
    const std::uint32_t n = cur.count, r = cur.ret, m = kReturnMap6[n][r], l = level8(n, r);
    const std::uint32_t cpr = (r == 1 ? 2u : 0u) + (r >= n ? 1u : 0u);
    const std::uint32_t ctx = (m << 1) | std::uint32_t(gps_changed), single = n == 1;

    std::int32_t diff = std::int32_t(std::uint32_t(cur.x) - std::uint32_t(f.x));
    c->ic_dx.encode(xy, c->dx_median[ctx].get(), diff, single);
    c->dx_median[ctx].add(diff);
    std::uint32_t k = c->ic_dx.k();
    diff = std::int32_t(std::uint32_t(cur.y) - std::uint32_t(f.y));
    c->ic_dy.encode(xy, c->dy_median[ctx].get(), diff, single + (k < 20 ? k & ~1u : 20));
    c->dy_median[ctx].add(diff);
    f.x = cur.x;
    f.y = cur.y;
    k = (c->ic_dx.k() + c->ic_dy.k()) / 2;
    c->ic_z.encode(*enc[kZ], c->last_z[l], cur.z, single + (k < 18 ? k & ~1u : 18));
    c->last_z[l] = f.z = cur.z;
    enc[kClass]->encode_symbol(lazy(c->class_model[((f.classification & 31) << 1) + (cpr == 3 ? 1 : 0)], 256, a),
                               cur.classification);
    f.classification = cur.classification;
    enc[kFlags]->encode_symbol(lazy(c->flag_model[(f.edge << 5) | (f.direction << 4) | f.class_flags], 64, a),
                               (std::uint32_t(cur.edge) << 5) | (std::uint32_t(cur.direction) << 4) | cur.class_flags);
    f.edge = cur.edge, f.direction = cur.direction, f.class_flags = cur.class_flags;
    const std::uint32_t at = (cpr << 1) | std::uint32_t(gps_changed);
    c->ic_intensity.encode(*enc[kIntensity], c->last_intensity[at], cur.intensity, cpr);
    c->last_intensity[at] = f.intensity = cur.intensity;
    if (cv & 8) c->ic_angle.encode(*enc[kAngle], f.angle, cur.angle, std::uint32_t(gps_changed));
    f.angle = cur.angle;
    enc[kUser]->encode_symbol(lazy(c->user_model[f.user / 4], 256, a), cur.user);
    f.user = cur.user;
    if (cv & 32) c->ic_source.encode(*enc[kSource], f.source, cur.source, 0);
    f.source = cur.source;
    if (gps_changed) c->gps.encode(*enc[kGps], cur.gps);
    f.gps = cur.gps;
    f.gps_changed = gps_changed;
    return context;
  }
};

using ColorEncoderChannel = ColorContext;

struct Color14Encoder {
  bool nir = false;
  ColorEncoderChannel ch[4];
  std::uint32_t current = 0;
  std::vector<std::uint8_t> rgb_bytes, nir_bytes;
  ArithmeticEncoder rgb_enc{rgb_bytes}, nir_enc{nir_bytes};

  void make(ColorEncoderChannel& c, const std::uint16_t (&from)[4], Arena& a) { c.init(from, nir, a); }
  void encode(const std::uint8_t* p, std::uint32_t context, bool v4, Arena& a) {
    std::uint16_t(*last)[4];
    ColorEncoderChannel& c = switch_channel(
        ch, current, context, v4, last, [&](ColorEncoderChannel& fresh, const std::uint16_t(&from)[4]) { make(fresh, from, a); });
    std::uint16_t v[4] = {0, 0, 0, 0};
    std::memcpy(v, p, nir ? 8 : 6);
    encode_rgb(rgb_enc, c.rgb, *last, v);
    std::memcpy(*last, v, 6);
    if (nir) {
      const std::uint16_t l = (*last)[3];
      const std::uint32_t sym = std::uint32_t((v[3] ^ l) & 0xFF ? 1 : 0) | std::uint32_t((v[3] ^ l) & 0xFF00 ? 2 : 0);
      nir_enc.encode_symbol(c.nir_used, sym);
      if (sym & 1) nir_enc.encode_symbol(c.nir_diff[0], std::uint8_t((v[3] & 255) - (l & 255)));
      if (sym & 2) nir_enc.encode_symbol(c.nir_diff[1], std::uint8_t((v[3] >> 8) - (l >> 8)));
      (*last)[3] = v[3];
    }
  }
};

struct BytesEncoderChannel {
  bool used = false;
  std::vector<std::uint8_t> last;
  std::vector<SymbolModel> models;
};

struct Bytes14Encoder {
  std::size_t count = 0;
  BytesEncoderChannel ch[4];
  std::uint32_t current = 0;
  std::vector<std::vector<std::uint8_t>> bytes;
  std::vector<std::unique_ptr<ArithmeticEncoder>> enc;

  void start(std::size_t n) {
    count = n;
    bytes.resize(n);
    for (auto& b : bytes) enc.push_back(std::make_unique<ArithmeticEncoder>(b));
  }
  void make(BytesEncoderChannel& c, const std::vector<std::uint8_t>& from, Arena& a) {
    c.last = from;
    c.models.assign(count, SymbolModel{});
    for (auto& m : c.models) m.init(256, a);
    c.used = true;
  }
  void encode(const std::uint8_t* p, std::uint32_t context, bool v4, Arena& a) {
    std::vector<std::uint8_t>* last;
    BytesEncoderChannel& c =
        switch_channel(ch, current, context, v4, last,
                       [&](BytesEncoderChannel& fresh, const std::vector<std::uint8_t>& from) { make(fresh, from, a); });
    for (std::size_t i = 0; i < count; ++i) {
      enc[i]->encode_symbol(c.models[i], std::uint8_t(p[i] - (*last)[i]));
      (*last)[i] = p[i];
    }
  }
};

void put32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  const auto* b = reinterpret_cast<const std::uint8_t*>(&v);
  out.insert(out.end(), b, b + 4);
}

}  // namespace

// One layered chunk (see io/laz_layered.cpp for its layout).
void encode_layered_chunk(const std::uint8_t* rec, std::uint64_t points, std::size_t R, int color, std::size_t extra, bool v4,
                          std::vector<std::uint8_t>& out) {
  out.insert(out.end(), rec, rec + R);
  auto arena = std::make_unique<Arena>();
  auto point = std::make_unique<Point14Encoder>();
  auto colors = std::make_unique<Color14Encoder>();
  Bytes14Encoder extras;
  Fields first;
  first.read(rec);
  point->current = first.channel;
  point->ch[first.channel].init(first, *arena);
  const std::size_t extra_at = 30 + (color == 0 ? 0 : color == 1 ? 6 : 8);
  if (color) {
    colors->nir = color == 2;
    std::uint16_t from[4] = {0, 0, 0, 0};
    std::memcpy(from, rec + 30, color == 2 ? 8 : 6);
    colors->current = first.channel;
    colors->make(colors->ch[first.channel], from, *arena);
  }
  if (extra) {
    extras.start(extra);
    extras.current = first.channel;
    extras.make(extras.ch[first.channel], std::vector<std::uint8_t>(rec + extra_at, rec + extra_at + extra), *arena);
  }
  for (std::uint64_t i = 1; i < points; ++i) {
    const std::uint8_t* p = rec + i * R;
    const std::uint32_t context = point->encode(p, *arena);
    if (color) colors->encode(p + 30, context, v4, *arena);
    if (extra) extras.encode(p + extra_at, context, v4, *arena);
  }
  // The layers in order: POINT14's nine, RGB (and NIR), each extra byte.
  std::vector<std::vector<std::uint8_t>*> layers;
  std::vector<ArithmeticEncoder*> encoders;
  for (std::size_t i = 0; i < kPointLayers; ++i) layers.push_back(&point->bytes[i]), encoders.push_back(point->enc[i].get());
  if (color) layers.push_back(&colors->rgb_bytes), encoders.push_back(&colors->rgb_enc);
  if (color == 2) layers.push_back(&colors->nir_bytes), encoders.push_back(&colors->nir_enc);
  for (std::size_t i = 0; i < extra; ++i) layers.push_back(&extras.bytes[i]), encoders.push_back(extras.enc[i].get());
  if (points > 1)
    for (ArithmeticEncoder* e : encoders) e->done();
  put32(out, std::uint32_t(points));
  for (auto* l : layers) put32(out, std::uint32_t(l->size()));
  for (auto* l : layers) out.insert(out.end(), l->begin(), l->end());
}

}  // namespace px::laz
