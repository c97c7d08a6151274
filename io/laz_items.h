// The parts of LASzip's item decoders that the point-wise (v2) and layered (v3/v4) items
// share: GPS time as up to four sequences of int64 deltas, and RGB as byte differences.
#pragma once

#include <cstdint>

#include "io/laz_codec.h"
#include "io/laz_internal.h"

namespace px::laz {

// GPS times are read as int64 (the double's bits). Up to four sequences (merged flight
// lines) each keep their last time and delta; a symbol says which multiple of the delta
// predicts the next time, or that a new sequence starts (high 32 bits coded against the
// current one's, low 32 bits raw), or that another sequence continues.
struct GpsTimeState {
  static constexpr std::uint32_t kMulti = 500;   // multipliers 1..499 coded directly, 500 saturates
  std::uint64_t time[4] = {0, 0, 0, 0};
  std::uint32_t delta[4] = {0, 0, 0, 0};     // the int32 delta of each sequence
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

}  // namespace px::laz
