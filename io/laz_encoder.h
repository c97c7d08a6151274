// LASzip's encoder side (io/laz_writer.cpp, io/laz_writer_layered.cpp): the range encoder
// and the integer compressor, on the models io/laz_codec.h's decoder uses. Internal to io/.
#pragma once

#include <cstdint>
#include <vector>

#include "core/status.h"
#include "io/laz_codec.h"
#include "io/laz_items.h"

namespace px::laz {

// The range encoder: the interval [base, base + length) narrows with each symbol; its top
// bytes go out as they settle, a carry running back through the bytes already out.
class ArithmeticEncoder {
 public:
  explicit ArithmeticEncoder(std::vector<std::uint8_t>& out) : out_(out), start_(out.size()) {}

  void encode_bit(BitModel& m, std::uint32_t sym) {
    const std::uint32_t x = m.bit_0_prob * (length_ >> kBitShift);
    if (sym == 0) {
      length_ = x;
      ++m.bit_0_count;
    } else {
      add(x);
      length_ -= x;
    }
    if (length_ < kMinLength) renormalise();
    if (--m.until_update == 0) m.update();
  }
  void encode_symbol(SymbolModel& m, std::uint32_t sym) {
    std::uint32_t x;
    if (sym == m.last_symbol) {
      x = m.distribution[sym] * (length_ >> kSymShift);
      add(x);
      length_ -= x;
    } else {
      x = m.distribution[sym] * (length_ >>= kSymShift);
      add(x);
      length_ = m.distribution[sym + 1] * length_ - x;
    }
    if (length_ < kMinLength) renormalise();
    ++m.counts[sym];
    if (--m.until_update == 0) m.update();
  }
  void write_bits(std::uint32_t bits, std::uint32_t sym) {  // 1 to 32 bits, the low 16 first above 19
    if (bits > 19) {
      write_raw(16, sym & 0xFFFF);
      sym >>= 16;
      bits -= 16;
    }
    write_raw(bits, sym);
  }
  void write_int(std::uint32_t v) {
    write_raw(16, v & 0xFFFF);
    write_raw(16, v >> 16);
  }
  // Settles the interval in one or two more bytes, then the zero bytes the decoder reads ahead.
  void done() {
    bool another_byte = true;
    if (length_ > 2 * kMinLength) {
      add(kMinLength);
      length_ = kMinLength >> 1;
    } else {
      add(kMinLength >> 1);
      length_ = kMinLength >> 9;
      another_byte = false;
    }
    renormalise();
    out_.push_back(0);
    out_.push_back(0);
    if (another_byte) out_.push_back(0);
  }

 private:
  void write_raw(std::uint32_t bits, std::uint32_t sym) {
    add(sym * (length_ >>= bits));
    if (length_ < kMinLength) renormalise();
  }
  void add(std::uint32_t x) {
    const std::uint32_t before = base_;
    base_ += x;
    if (base_ < before) {  // carry
      std::size_t i = out_.size();
      while (i > start_ && out_[i - 1] == 0xFF) out_[--i] = 0;
      PX_ASSERT(i > start_);  // base + length never passes 2^32 beyond the first byte
      ++out_[i - 1];
    }
  }
  void renormalise() {
    do {
      out_.push_back(std::uint8_t(base_ >> 24));
      base_ <<= 8;
    } while ((length_ <<= 8) < kMinLength);
  }

  std::vector<std::uint8_t>& out_;
  std::size_t start_;
  std::uint32_t base_ = 0, length_ = kMaxLength;
};

class IntegerEncoder : public IntegerCoder {
 public:
  void encode(ArithmeticEncoder& enc, std::int32_t pred, std::int32_t real, std::uint32_t context) {
    std::int32_t corr = std::int32_t(std::uint32_t(real) - std::uint32_t(pred));
    if (range_ != 0) {
      const std::int32_t corr_max = corr_min_ + std::int32_t(range_) - 1;
      if (corr < corr_min_) corr += std::int32_t(range_);
      else if (corr > corr_max) corr -= std::int32_t(range_);
    }
    // The class k: the bit length of |c| (c <= 0) or c - 1 (c > 0).
    std::uint32_t c1 = corr <= 0 ? 0u - std::uint32_t(corr) : std::uint32_t(corr) - 1;
    k_ = 0;
    while (c1) {
      c1 >>= 1;
      ++k_;
    }
    enc.encode_symbol(class_model(context), k_);
    if (k_ == 0) {
      enc.encode_bit(corrector0_, std::uint32_t(corr));
      return;
    }
    if (k_ >= 32) return;  // corr_min itself
    std::uint32_t c = corr < 0 ? std::uint32_t(corr) + ((1u << k_) - 1) : std::uint32_t(corr) - 1;
    if (k_ <= bits_high_) {
      enc.encode_symbol(corrector_model(k_), c);
    } else {
      const std::uint32_t low_bits = k_ - bits_high_;
      enc.encode_symbol(corrector_model(k_), c >> low_bits);
      enc.write_bits(low_bits, c & ((1u << low_bits) - 1));
    }
  }
};

// One layered chunk of formats 6-8 (io/laz_writer_layered.cpp): points records of R bytes
// from rec; color 0 (none), 1 (RGB14) or 2 (RGBNIR14); extra bytes; items v4 or v3.
void encode_layered_chunk(const std::uint8_t* rec, std::uint64_t points, std::size_t R, int color, std::size_t extra, bool v4,
                          std::vector<std::uint8_t>& out);

// GPS time, the decoder's sequences chosen here (io/laz_items.h's GpsTimeState, the other
// way). v2 (GPSTIME11) and v3 (POINT14) number the cases differently: v2 has an "unchanged"
// code in both models, v3 signals a change in POINT14's changed values instead.
struct GpsTimeEncoder {
  static constexpr std::int32_t kMulti = 500, kMultiMinus = -10;
  std::uint64_t time[4] = {0, 0, 0, 0};
  std::int32_t delta[4] = {0, 0, 0, 0};
  std::int32_t extreme[4] = {0, 0, 0, 0};
  std::uint32_t last = 0, next = 0;
  bool v2 = true;
  SymbolModel multi_model, zero_model;
  IntegerEncoder ic;

  void init(std::uint64_t first, bool version2, Arena& a) {
    *this = GpsTimeEncoder{};
    v2 = version2;
    time[0] = first;
    multi_model.init(v2 ? 516 : 515, a);
    zero_model.init(v2 ? 6 : 5, a);
    ic.init(32, 9, a);
  }
  void init_layered(std::uint64_t first, Arena& a) { init(first, false, a); }  // POINT14's numbering
  // The int64 difference, if it fits in 32 bits.
  static bool small(std::uint64_t a, std::uint64_t b, std::int32_t& d) {
    const std::int64_t diff = std::int64_t(a - b);
    d = std::int32_t(diff);
    return diff == std::int64_t(d);
  }
  // Another sequence (1 to 3 on from the last) the time continues, or 4.
  std::uint32_t other_sequence(std::uint64_t t) const {
    std::uint32_t i = 1;
    for (std::int32_t d; i < 4 && !small(t, time[(last + i) & 3], d);) ++i;
    return i;
  }
  void count_extreme(std::int32_t d) {
    if (++extreme[last] > 3) {
      delta[last] = d;
      extreme[last] = 0;
    }
  }
  void new_sequence(ArithmeticEncoder& e, std::uint64_t t) {
    ic.encode(e, std::int32_t(time[last] >> 32), std::int32_t(t >> 32), 8);
    e.write_int(std::uint32_t(t));
    next = (next + 1) & 3;
    last = next;
    delta[last] = 0;
    extreme[last] = 0;
    time[last] = t;
  }
  void encode(ArithmeticEncoder& e, std::uint64_t t) {
    const std::uint32_t zero_delta = v2 ? 1 : 0, code_full = v2 ? 512 : 511;
    for (;;) {
      std::int32_t d;
      if (delta[last] == 0) {
        // v2 only: v3 has no symbol for an unchanged time (POINT14 codes none, but a time may
        // equal another sequence's last one, switched to below: a zero difference there).
        if (v2 && t == time[last]) {
          e.encode_symbol(zero_model, 0);
        } else if (small(t, time[last], d)) {
          e.encode_symbol(zero_model, zero_delta);
          ic.encode(e, 0, d, 0);
          delta[last] = d;
          extreme[last] = 0;
          time[last] = t;
        } else if (const std::uint32_t i = other_sequence(t); i < 4) {
          e.encode_symbol(zero_model, zero_delta + 1 + i);
          last = (last + i) & 3;
          continue;
        } else {
          e.encode_symbol(zero_model, zero_delta + 1);
          new_sequence(e, t);
        }
        return;
      }
      if (v2 && t == time[last]) {
        e.encode_symbol(multi_model, 511);  // v2's unchanged (v3's 511 starts a sequence)
        return;
      }
      if (small(t, time[last], d)) {
        const std::int32_t D = delta[last];
        const float ratio = float(d) / float(D), rounded = ratio >= 0 ? ratio + 0.5f : ratio - 0.5f;
        const std::int32_t multi = rounded >= 1e6f ? 1000000 : rounded <= -1e6f ? -1000000 : std::int32_t(rounded);
        auto times = [](std::int32_t m, std::int32_t v) { return std::int32_t(std::uint32_t(m) * std::uint32_t(v)); };
        if (multi == 1) {
          e.encode_symbol(multi_model, 1);
          ic.encode(e, D, d, 1);
          extreme[last] = 0;
        } else if (multi > 0 && multi < kMulti) {
          e.encode_symbol(multi_model, std::uint32_t(multi));
          ic.encode(e, times(multi, D), d, multi < 10 ? 2 : 3);
        } else if (multi >= kMulti) {
          e.encode_symbol(multi_model, kMulti);
          ic.encode(e, times(kMulti, D), d, 4);
          count_extreme(d);
        } else if (multi < 0 && multi > kMultiMinus) {
          e.encode_symbol(multi_model, std::uint32_t(kMulti - multi));
          ic.encode(e, times(multi, D), d, 5);
        } else if (multi < 0) {
          e.encode_symbol(multi_model, std::uint32_t(kMulti - kMultiMinus));
          ic.encode(e, times(kMultiMinus, D), d, 6);
          count_extreme(d);
        } else {
          e.encode_symbol(multi_model, 0);
          ic.encode(e, 0, d, 7);
          count_extreme(d);
        }
        time[last] = t;
        return;
      }
      if (const std::uint32_t i = other_sequence(t); i < 4) {
        e.encode_symbol(multi_model, code_full + i);
        last = (last + i) & 3;
        continue;
      }
      e.encode_symbol(multi_model, code_full);
      new_sequence(e, t);
      return;
    }
  }
};

// RGB from the last colour (io/laz_items.h's decode_rgb, the other way).
inline void encode_rgb(ArithmeticEncoder& e, RgbModels& m, const std::uint16_t* last, const std::uint16_t* c) {
  auto changed = [](std::uint32_t a, std::uint32_t b, std::uint32_t mask) { return std::uint32_t(((a ^ b) & mask) != 0); };
  const std::uint32_t grey =
      changed(c[0], c[1], 0x00FF) | changed(c[0], c[2], 0x00FF) | changed(c[0], c[1], 0xFF00) | changed(c[0], c[2], 0xFF00);
  const std::uint32_t sym = changed(last[0], c[0], 0x00FF) | (changed(last[0], c[0], 0xFF00) << 1) |
                            (changed(last[1], c[1], 0x00FF) << 2) | (changed(last[1], c[1], 0xFF00) << 3) |
                            (changed(last[2], c[2], 0x00FF) << 4) | (changed(last[2], c[2], 0xFF00) << 5) | (grey << 6);
  e.encode_symbol(m.used, sym);
  std::int32_t diff_l = 0, diff_h = 0;
  if (sym & 1) {
    diff_l = std::int32_t(c[0] & 255) - (last[0] & 255);
    e.encode_symbol(m.diff[0], std::uint8_t(diff_l));
  }
  if (sym & 2) {
    diff_h = std::int32_t(c[0] >> 8) - (last[0] >> 8);
    e.encode_symbol(m.diff[1], std::uint8_t(diff_h));
  }
  if (sym & 64) {
    if (sym & 4) e.encode_symbol(m.diff[2], std::uint8_t(std::int32_t(c[1] & 255) - clamp8(diff_l + (last[1] & 255))));
    if (sym & 16) {
      diff_l = (diff_l + std::int32_t(c[1] & 255) - (last[1] & 255)) / 2;
      e.encode_symbol(m.diff[4], std::uint8_t(std::int32_t(c[2] & 255) - clamp8(diff_l + (last[2] & 255))));
    }
    if (sym & 8) e.encode_symbol(m.diff[3], std::uint8_t(std::int32_t(c[1] >> 8) - clamp8(diff_h + (last[1] >> 8))));
    if (sym & 32) {
      diff_h = (diff_h + std::int32_t(c[1] >> 8) - (last[1] >> 8)) / 2;
      e.encode_symbol(m.diff[5], std::uint8_t(std::int32_t(c[2] >> 8) - clamp8(diff_h + (last[2] >> 8))));
    }
  }
}

}  // namespace px::laz
