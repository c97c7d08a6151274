// The parts of LASzip's item decoders that the point-wise (v2) and layered (v3/v4) items
// share: GPS time as up to four sequences of int64 deltas, and RGB as byte differences.
#pragma once

#include <cstdint>
#include <cstring>

#include "io/laz_codec.h"
#include "io/laz_internal.h"

namespace px::laz {

// Little-endian loads and stores of record fields (the host is little-endian: io/las.cpp).
template <typename T>
T load_le(const std::uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
template <typename T>
void store_le(std::uint8_t* p, T v) {
  std::memcpy(p, &v, sizeof v);
}

// Context of the return number r and the number of returns n (3 bits each): valid pairs
// map to 0..14, the rest to other contexts (files that count from 0, or mix the two up).
constexpr std::uint8_t kReturnMap[8][8] = {{15, 14, 13, 12, 11, 10, 9, 8},  {14, 0, 1, 3, 6, 10, 10, 9},
                                           {13, 1, 2, 4, 7, 11, 11, 10},    {12, 3, 4, 5, 8, 12, 12, 11},
                                           {11, 6, 7, 8, 9, 13, 13, 12},    {10, 10, 11, 12, 13, 14, 14, 13},
                                           {9, 10, 11, 12, 13, 14, 15, 14}, {8, 9, 10, 11, 12, 13, 14, 15}};
// |n - r|: how far into the pulse (the z prediction's context).
constexpr std::uint8_t kReturnLevel[8][8] = {{0, 1, 2, 3, 4, 5, 6, 7}, {1, 0, 1, 2, 3, 4, 5, 6}, {2, 1, 0, 1, 2, 3, 4, 5},
                                             {3, 2, 1, 0, 1, 2, 3, 4}, {4, 3, 2, 1, 0, 1, 2, 3}, {5, 4, 3, 2, 1, 0, 1, 2},
                                             {6, 5, 4, 3, 2, 1, 0, 1}, {7, 6, 5, 4, 3, 2, 1, 0}};

// POINT14's return contexts (4 bits each): the return map folded to 6 contexts, and
// min(|n - r|, 7).
constexpr std::uint8_t kReturnMap6[16][16] = {
    {0, 1, 2, 3, 4, 5, 3, 4, 4, 5, 5, 5, 5, 5, 5, 5}, {1, 0, 1, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3},
    {2, 1, 2, 4, 4, 4, 4, 4, 4, 4, 4, 3, 3, 3, 3, 3}, {3, 3, 4, 5, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4},
    {4, 3, 4, 4, 5, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4}, {5, 3, 4, 4, 4, 5, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4},
    {3, 3, 4, 4, 4, 4, 5, 4, 4, 4, 4, 4, 4, 4, 4, 4}, {4, 3, 4, 4, 4, 4, 4, 5, 4, 4, 4, 4, 4, 4, 4, 4},
    {4, 3, 4, 4, 4, 4, 4, 4, 5, 4, 4, 4, 4, 4, 4, 4}, {5, 3, 4, 4, 4, 4, 4, 4, 4, 5, 4, 4, 4, 4, 4, 4},
    {5, 3, 4, 4, 4, 4, 4, 4, 4, 4, 5, 4, 4, 4, 4, 4}, {5, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 5, 5, 4, 4, 4},
    {5, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 5, 5, 5, 4, 4}, {5, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 4, 5, 5, 5, 4},
    {5, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 5, 5, 5}, {5, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 5, 5}};
// min(|n - r|, 7)
constexpr std::uint8_t level8(std::uint32_t n, std::uint32_t r) {
  const std::uint32_t d = n > r ? n - r : r - n;
  return std::uint8_t(d < 7 ? d : 7);
}

// POINT10 v2's state, the decoder's (laz_pointwise.cpp Point10) and the encoder's (laz_writer.cpp
// Point10Encoder): the last record's fields, the per-return predictors and the models. IC is
// IntegerDecoder or IntegerEncoder. init: from a chunk's first record (20 raw bytes), the models
// in a.
template <class IC>
struct Point10State {
  std::int32_t x = 0, y = 0, z = 0;
  std::uint16_t source = 0;
  std::uint8_t bits = 0, classification = 0, angle = 0, user = 0;
  std::uint16_t last_intensity[16] = {};
  Median5 dx_median[16], dy_median[16];
  std::int32_t last_z[8] = {};
  SymbolModel changed, angle_model[2], bits_model[256], class_model[256], user_model[256];
  IC ic_intensity, ic_source, ic_dx, ic_dy, ic_z;

  void init(const std::uint8_t* raw, Arena& a) {
    x = load_le<std::int32_t>(raw);
    y = load_le<std::int32_t>(raw + 4);
    z = load_le<std::int32_t>(raw + 8);
    bits = raw[14];
    classification = raw[15];
    angle = raw[16];
    user = raw[17];
    source = load_le<std::uint16_t>(raw + 18);
    changed.init(64, a);
    angle_model[0].init(256, a);
    angle_model[1].init(256, a);
    ic_intensity.init(16, 4, a);
    ic_source.init(16, 1, a);
    ic_dx.init(32, 2, a);
    ic_dy.init(32, 22, a);
    ic_z.init(32, 20, a);
  }
};

// The fields of a POINT14 record (30 bytes) that predictions read.
struct Fields {
  std::int32_t x = 0, y = 0, z = 0;
  std::uint16_t intensity = 0, source = 0;
  std::uint8_t ret = 0, count = 0;  // return number and number of returns (4 bits each)
  std::uint8_t class_flags = 0, channel = 0, direction = 0, edge = 0;
  std::uint8_t classification = 0, user = 0;
  std::int16_t angle = 0;
  std::uint64_t gps = 0;  // the double's bits
  bool gps_changed = false;

  void read(const std::uint8_t* p) {
    x = load_le<std::int32_t>(p);
    y = load_le<std::int32_t>(p + 4);
    z = load_le<std::int32_t>(p + 8);
    intensity = load_le<std::uint16_t>(p + 12);
    ret = p[14] & 15;
    count = p[14] >> 4;
    class_flags = p[15] & 15;
    channel = (p[15] >> 4) & 3;
    direction = (p[15] >> 6) & 1;
    edge = p[15] >> 7;
    classification = p[16];
    user = p[17];
    angle = load_le<std::int16_t>(p + 18);
    source = load_le<std::uint16_t>(p + 20);
    gps = load_le<std::uint64_t>(p + 22);
    gps_changed = false;
  }
  void write(std::uint8_t* p) const {
    store_le(p, x);
    store_le(p + 4, y);
    store_le(p + 8, z);
    store_le(p + 12, intensity);
    p[14] = std::uint8_t(ret | (count << 4));
    p[15] = std::uint8_t(class_flags | (channel << 4) | (direction << 6) | (edge << 7));
    p[16] = classification;
    p[17] = user;
    store_le(p + 18, angle);
    store_le(p + 20, source);
    store_le(p + 22, gps);
  }
};

// GPS times are read as int64 (the double's bits). Up to four sequences (merged flight
// lines) each keep their last time and delta; a symbol says which multiple of the delta
// predicts the next time, or that a new sequence starts (high 32 bits coded against the
// current one's, low 32 bits raw), or that another sequence continues.
struct GpsTimeState {
  static constexpr std::uint32_t kMulti = 500;  // multipliers 1..499 coded directly, 500 saturates
  std::uint64_t time[4] = {0, 0, 0, 0};
  std::uint32_t delta[4] = {0, 0, 0, 0};    // the int32 delta of each sequence
  std::uint32_t extreme[4] = {0, 0, 0, 0};  // how often in a row the delta was outside the coded range
  std::uint32_t last = 0, next = 0;
  SymbolModel multi, zero;
  IntegerDecoder ic;

  void init(std::uint64_t first, std::uint32_t multi_symbols, std::uint32_t zero_symbols, Arena& arena) {
    *this = GpsTimeState{};
    time[0] = first;
    multi.init(multi_symbols, arena);
    zero.init(zero_symbols, arena);
    ic.init(32, 9, arena);
  }
  void init_layered(std::uint64_t first, Arena& arena) { init(first, 515, 5, arena); }  // POINT14's numbering
  void count_extreme(std::int32_t d) {
    if (++extreme[last] > 3) {
      delta[last] = std::uint32_t(d);
      extreme[last] = 0;
    }
  }
  // The delta is predicted by `multi` times the sequence's (0, 2..499, 500, 501..510 for -1..-10).
  void add_multiple(ArithmeticDecoder& d, std::uint32_t m) {
    std::int32_t diff;
    const std::uint32_t D = delta[last];
    if (m == 0) {
      diff = ic.decode(d, 0, 7);
      count_extreme(diff);
    } else if (m < kMulti) {
      diff = ic.decode(d, std::int32_t(m * D), m < 10 ? 2 : 3);
    } else if (m == kMulti) {
      diff = ic.decode(d, std::int32_t(kMulti * D), 4);
      count_extreme(diff);
    } else {
      const std::int32_t neg = std::int32_t(kMulti) - std::int32_t(m);  // -1 .. -10
      if (neg > -10) {
        diff = ic.decode(d, std::int32_t(std::uint32_t(neg) * D), 5);
      } else {
        diff = ic.decode(d, std::int32_t(std::uint32_t(-10) * D), 6);
        count_extreme(diff);
      }
    }
    time[last] += std::uint64_t(std::int64_t(diff));
  }
  void first_delta(ArithmeticDecoder& d) {  // after a zero delta: a 32-bit one
    const std::int32_t diff = ic.decode(d, 0, 0);
    delta[last] = std::uint32_t(diff);
    time[last] += std::uint64_t(std::int64_t(diff));
    extreme[last] = 0;
  }
  void next_delta(ArithmeticDecoder& d) {  // multiplier 1: the delta repeats
    time[last] += std::uint64_t(std::int64_t(ic.decode(d, std::int32_t(delta[last]), 1)));
    extreme[last] = 0;
  }
  void new_sequence(ArithmeticDecoder& d) {
    next = (next + 1) & 3;
    const std::uint32_t high = std::uint32_t(ic.decode(d, std::int32_t(time[last] >> 32), 8));
    time[next] = (std::uint64_t(high) << 32) | d.read_int();
    last = next;
    delta[last] = 0;
    extreme[last] = 0;
  }
};

struct RgbModels {
  SymbolModel used, diff[6];
  void init(Arena& arena) {
    used.init(128, arena);
    for (auto& m : diff) m.init(256, arena);
  }
};

// RGB from the last colour: bits 0-5 of a symbol say which of the six bytes changed, bit 6
// that G and B differ from R; G's and B's bytes are predicted by R's change (and G's).
inline void decode_rgb(ArithmeticDecoder& d, RgbModels& m, const std::uint16_t* last, std::uint16_t* rgb) {
  const std::uint32_t sym = d.decode_symbol(m.used);
  std::uint32_t r, g, b;
  r = (sym & 1) ? fold8(std::int32_t(d.decode_symbol(m.diff[0])) + (last[0] & 255)) : (last[0] & 255);
  r |= (sym & 2) ? std::uint32_t(fold8(std::int32_t(d.decode_symbol(m.diff[1])) + (last[0] >> 8))) << 8 : (last[0] & 0xFF00);
  if (sym & 64) {
    std::int32_t diff = std::int32_t(r & 255) - (last[0] & 255);
    g = (sym & 4) ? fold8(std::int32_t(d.decode_symbol(m.diff[2])) + clamp8(diff + (last[1] & 255))) : (last[1] & 255);
    if (sym & 16) {
      const std::int32_t corr = std::int32_t(d.decode_symbol(m.diff[4]));
      diff = (diff + std::int32_t(g & 255) - (last[1] & 255)) / 2;
      b = fold8(corr + clamp8(diff + (last[2] & 255)));
    } else {
      b = last[2] & 255;
    }
    diff = std::int32_t(r >> 8) - (last[0] >> 8);
    if (sym & 8) {
      g |= std::uint32_t(fold8(std::int32_t(d.decode_symbol(m.diff[3])) + clamp8(diff + (last[1] >> 8)))) << 8;
    } else {
      g |= last[1] & 0xFF00;
    }
    if (sym & 32) {
      const std::int32_t corr = std::int32_t(d.decode_symbol(m.diff[5]));
      diff = (diff + std::int32_t(g >> 8) - (last[1] >> 8)) / 2;
      b |= std::uint32_t(fold8(corr + clamp8(diff + (last[2] >> 8)))) << 8;
    } else {
      b |= last[2] & 0xFF00;
    }
  } else {
    g = b = r;
  }
  rgb[0] = std::uint16_t(r);
  rgb[1] = std::uint16_t(g);
  rgb[2] = std::uint16_t(b);
}

// POINT14's layers, in chunk order.
enum Layer { kXY, kZ, kClass, kFlags, kIntensity, kAngle, kUser, kSource, kGps, kPointLayers };

// One scanner channel's context of POINT14, for either direction (Integer: IntegerDecoder or
// IntegerEncoder; Gps: GpsTimeState or GpsTimeEncoder): the last point of the channel, the
// predictions' history and the models. A channel first seen in a chunk starts from the
// previous point of any channel.
template <typename Integer, typename Gps>
struct Point14Context {
  bool used = false;
  Fields last;
  std::uint16_t last_intensity[8] = {};
  std::int32_t last_z[8] = {};
  Median5 dx_median[12], dy_median[12];
  SymbolModel changed[8], channel_model, return_gps_same, count_model[16], return_model[16];
  SymbolModel class_model[64], flag_model[64], user_model[64];
  Integer ic_dx, ic_dy, ic_z, ic_intensity, ic_angle, ic_source;
  Gps gps;

  void init(const Fields& from, Arena& a) {
    for (auto& m : changed) m.init(128, a);
    channel_model.init(3, a);
    return_gps_same.init(13, a);
    ic_dx.init(32, 2, a);
    ic_dy.init(32, 22, a);
    ic_z.init(32, 20, a);
    ic_intensity.init(16, 4, a);
    ic_angle.init(16, 2, a);
    ic_source.init(16, 1, a);
    gps.init_layered(from.gps, a);
    for (auto& v : last_z) v = from.z;
    for (auto& v : last_intensity) v = from.intensity;
    last = from;
    last.gps_changed = false;
    used = true;
  }
};

// RGB, NIR and extra bytes keep last values per scanner channel; this is the context for a
// record whose POINT14 passed `context` (the channel it switched to, else 0). A channel new in
// the chunk starts from the current one's last values; on a switch to a channel seen before,
// v3 keeps predicting from (and updating) the current one's, v4 uses the channel's own. last
// is set to the values to predict from; init(channel, from) makes a new channel.
template <typename Channel, typename Last, typename Init>
Channel& switch_channel(Channel (&ch)[4], std::uint32_t& current, std::uint32_t context, bool v4, Last*& last, Init&& init) {
  last = &ch[current].last;
  if (current != context) {
    current = context;
    if (!ch[current].used) {
      init(ch[current], *last);
      last = &ch[current].last;
    } else if (v4) {
      last = &ch[current].last;
    }
  }
  return ch[current];
}

// One scanner channel's RGB (and NIR) context, either direction: last values and models.
struct ColorContext {
  bool used = false;
  std::uint16_t last[4] = {0, 0, 0, 0};  // R, G, B, NIR
  RgbModels rgb;
  SymbolModel nir_used, nir_diff[2];
  void init(const std::uint16_t (&from)[4], bool nir, Arena& a) {
    rgb.init(a);
    if (nir) {
      nir_used.init(4, a);
      nir_diff[0].init(256, a);
      nir_diff[1].init(256, a);
    }
    std::memcpy(last, from, sizeof last);
    used = true;
  }
};

}  // namespace px::laz
