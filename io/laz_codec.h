// LASzip's entropy coder, decoding side: the 32-bit range decoder, its adaptive bit and
// symbol models, raw bit reads, and the integer decompressor that LASzip builds every field
// prediction on. Written from Isenburg's LASzip paper (PE&RS 2013), LASzip's
// design/specification.rst and a reading of LASzip's and laz-perf's decoders (Apache-2.0);
// the coder itself is Said's "fast arithmetic coding" (HPL-2004-76): 32-bit interval,
// models updated periodically, symbol decoding by table look-up and bisection.
//
// Internal to io/ (io/laz.cpp and the item decoders); io/laz.h is the reader's interface.
//
// Bounds: a decoder reads only the bytes [begin, end) it was given. Past end it reads zeros
// and records the overrun, which the chunk decoder reports as an error after the chunk: a
// corrupt stream can make the arithmetic produce garbage values, but never a read or a write
// outside a buffer (every table index below is bounded by construction or clamped).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

namespace px::laz {

// The coder's per-symbol functions are inlined into each item's decoder: a call per symbol
// cost a fifth of the decoding (GCC kept IntegerDecoder::decode out of line at -O2).
#define PX_LAZ_INLINE [[gnu::always_inline]] inline

constexpr std::uint32_t kMinLength = 0x01000000u;  // renormalise below this interval length
constexpr std::uint32_t kMaxLength = 0xFFFFFFFFu;
constexpr std::uint32_t kBitShift = 13;  // bit models: length bits dropped before the product
constexpr std::uint32_t kBitMaxCount = 1u << kBitShift;
constexpr std::uint32_t kSymShift = 15;  // symbol models: the same
constexpr std::uint32_t kSymMaxCount = 1u << kSymShift;

// Storage for the models of one chunk's decoding: bump-allocated words, freed together.
class Arena {
 public:
  std::uint32_t* take(std::size_t words);

 private:
  std::vector<std::unique_ptr<std::uint32_t[]>> blocks_;
  std::size_t used_ = 0, capacity_ = 0;
};

// Adaptive binary model: P(0) in 13 bits, recomputed every update_cycle bits (4, growing by
// 5/4 up to 64), counts halved past 2^13.
struct BitModel {
  std::uint32_t update_cycle = 4, until_update = 4;
  std::uint32_t bit_0_prob = 1u << (kBitShift - 1), bit_0_count = 1, bit_count = 2;
  void update();
};

// Adaptive model of `symbols` symbols (2 to 2048): counts, the cumulative distribution in 15
// bits and, above 16 symbols, a decoder table of 2^table_bits entries (1 to 2 a symbol) that
// brackets the symbol of a given distribution value. Updated every update_cycle symbols
// ((n + 6) / 2 at first, growing by 5/4 up to 8 (n + 6)); counts halved when their total
// passes 2^15.
struct SymbolModel {
  std::uint32_t* distribution = nullptr;  // symbols words; then the counts; then the table (or none)
  std::uint32_t* counts = nullptr;
  std::uint32_t* table = nullptr;
  std::uint32_t symbols = 0, last_symbol = 0, total_count = 0, update_cycle = 0, until_update = 0;
  std::uint32_t table_shift = 0, table_size = 0;

  bool ready() const { return distribution != nullptr; }
  // Allocates from arena (first call) and resets to equiprobable counts.
  void init(std::uint32_t n, Arena& arena);
  void update();
};

class ArithmeticDecoder {
 public:
  // Starts decoding [begin, end): the first four bytes are the initial value.
  void init(const std::uint8_t* begin, const std::uint8_t* end) {
    p_ = begin;
    end_ = end;
    overrun_ = false;
    length_ = kMaxLength;
    value_ = std::uint32_t(next()) << 24;
    value_ |= std::uint32_t(next()) << 16;
    value_ |= std::uint32_t(next()) << 8;
    value_ |= std::uint32_t(next());
  }
  // True once the decoder wanted a byte past its end.
  bool overrun() const { return overrun_; }
  const std::uint8_t* position() const { return p_; }

  PX_LAZ_INLINE std::uint32_t decode_bit(BitModel& m) {
    const std::uint32_t x = m.bit_0_prob * (length_ >> kBitShift);
    std::uint32_t sym;
    if (value_ < x) {
      sym = 0;
      length_ = x;
      ++m.bit_0_count;
    } else {
      sym = 1;
      value_ -= x;
      length_ -= x;
    }
    settle();
    if (--m.until_update == 0) m.update();
    return sym;
  }

  PX_LAZ_INLINE std::uint32_t decode_symbol(SymbolModel& m) {
    std::uint32_t sym, x, y = length_;
    if (m.table) {
      // The table gives the symbols whose range may hold dv; bisection finishes.
      const std::uint32_t dv = value_ / (length_ >>= kSymShift);
      std::uint32_t t = dv >> m.table_shift;
      if (t > m.table_size) t = m.table_size;  // only a corrupt stream gets here (value >= length)
      sym = m.table[t];
      std::uint32_t n = m.table[t + 1] + 1;
      while (n > sym + 1) {
        const std::uint32_t k = (sym + n) >> 1;
        if (m.distribution[k] > dv) n = k;
        else sym = k;
      }
      x = m.distribution[sym] * length_;
      if (sym != m.last_symbol) y = m.distribution[sym + 1] * length_;
    } else {
      // Small alphabets: bisection with products only.
      x = sym = 0;
      length_ >>= kSymShift;
      std::uint32_t n = m.symbols, k = n >> 1;
      do {
        const std::uint32_t z = length_ * m.distribution[k];
        if (z > value_) {
          n = k;
          y = z;
        } else {
          sym = k;
          x = z;
        }
      } while ((k = (sym + n) >> 1) != sym);
    }
    value_ -= x;
    length_ = y - x;
    settle();
    ++m.counts[sym];
    if (--m.until_update == 0) m.update();
    return sym;
  }

  // Raw (equiprobable) reads.
  std::uint32_t read_bit() { return read_raw(1); }
  std::uint32_t read_bits(std::uint32_t bits) {  // 1 to 32
    if (bits > 19) {
      const std::uint32_t low = read_raw(16);
      return (read_bits(bits - 16) << 16) | low;
    }
    return read_raw(bits);
  }
  std::uint32_t read_short() { return read_raw(16); }
  std::uint32_t read_int() {
    const std::uint32_t low = read_raw(16);
    return (read_raw(16) << 16) | low;
  }

 private:
  PX_LAZ_INLINE std::uint32_t read_raw(std::uint32_t bits) {  // 1 to 19 bits
    const std::uint32_t sym = value_ / (length_ >>= bits);
    value_ -= length_ * sym;
    settle();
    return sym;
  }
  std::uint8_t next() {
    if (p_ != end_) return *p_++;
    overrun_ = true;
    return 0;
  }
  // After each symbol: length_ back to 2^24 or more, a byte at a time. (Tried, callgrind on
  // autzen_trim: all bytes due in one load, 5% more instructions and as many mispredictions;
  // the same without a branch on whether any are due, 14% fewer mispredictions but 22% more
  // instructions; neither faster.)
  PX_LAZ_INLINE void settle() {
    if (length_ < kMinLength) {
      do {
        value_ = (value_ << 8) | next();
      } while ((length_ <<= 8) < kMinLength);
    }
  }

  const std::uint8_t* p_ = nullptr;
  const std::uint8_t* end_ = nullptr;
  std::uint32_t value_ = 0, length_ = kMaxLength;
  bool overrun_ = false;
};

// LASzip's integer compressor: a value is its prediction plus a corrector c. The corrector's
// magnitude class k (c in [-(2^k - 1), -2^(k-1)] or [2^(k-1) + 1, 2^k], or c in {0, 1} for
// k = 0) is a symbol of one of `contexts` models; the offset within the class is a symbol of
// a per-k model (k <= bits_high), or that model's high bits plus k - bits_high raw bits.
// Results wrap into the value's range (2^bits; 32 bits wraps as uint32). IntegerCoder holds
// the models both directions share; IntegerDecoder and (io/laz_writer.cpp) IntegerEncoder code.
class IntegerCoder {
 public:
  static constexpr std::uint32_t kMaxContexts = 32;
  void init(std::uint32_t bits, std::uint32_t contexts, Arena& arena, std::uint32_t bits_high = 8);
  // The last corrector's class k, which the next field's context uses.
  std::uint32_t k() const { return k_; }

 protected:
  // Models are made on first use (a chunk of a few points touches few of them); a model's
  // state depends only on the symbols it coded, so this codes as making them all up front.
  SymbolModel& class_model(std::uint32_t context) {
    SymbolModel& m = bits_[context];
    if (!m.ready()) m.init(corr_bits_ + 1, *arena_);
    return m;
  }
  SymbolModel& corrector_model(std::uint32_t k) {  // 1 <= k < 32
    SymbolModel& m = correctors_[k];
    if (!m.ready()) m.init(1u << (k <= bits_high_ ? k : bits_high_), *arena_);
    return m;
  }

  Arena* arena_ = nullptr;
  std::uint32_t k_ = 0, corr_bits_ = 0, range_ = 0, bits_high_ = 8;
  std::int32_t corr_min_ = 0;
  SymbolModel bits_[kMaxContexts];
  BitModel corrector0_;
  SymbolModel correctors_[33];  // [1, corr_bits]
};

class IntegerDecoder : public IntegerCoder {
 public:
  PX_LAZ_INLINE std::int32_t decode(ArithmeticDecoder& dec, std::int32_t pred, std::uint32_t context) {
    std::uint32_t real = std::uint32_t(pred) + std::uint32_t(corrector(dec, context));
    if (range_ != 0) {
      if (std::int32_t(real) < 0) real += range_;
      else if (real >= range_) real -= range_;
    }
    return std::int32_t(real);
  }

 private:
  PX_LAZ_INLINE std::int32_t corrector(ArithmeticDecoder& dec, std::uint32_t context) {
    k_ = dec.decode_symbol(class_model(context));
    if (k_ == 0) return std::int32_t(dec.decode_bit(corrector0_));
    if (k_ >= 32) return corr_min_;
    std::uint32_t c;
    if (k_ <= bits_high_) {
      c = dec.decode_symbol(corrector_model(k_));
    } else {
      const std::uint32_t low_bits = k_ - bits_high_;
      c = dec.decode_symbol(corrector_model(k_)) << low_bits;
      c |= dec.read_bits(low_bits);
    }
    // Back from [0, 2^k) to the two halves of the class (a select, not a branch: which half is
    // a coin toss the predictor missed 1.5 times a point).
    const std::uint32_t size = 1u << k_, upper = 0u - std::uint32_t(c >= (size >> 1));  // all ones: c + 1
    return std::int32_t(c - (size - 1) + (size & upper));
  }
};

// The median of the last five values, kept sorted with the side the next value enters
// from (LASzip's StreamingMedian5): the prediction of x and y differences.
struct Median5 {
  std::int32_t v[5] = {0, 0, 0, 0, 0};
  bool high = true;
  std::int32_t get() const { return v[2]; }
  void add(std::int32_t x) {
    if (high) {
      if (x < v[2]) {
        v[4] = v[3];
        v[3] = v[2];
        if (x < v[0]) {
          v[2] = v[1];
          v[1] = v[0];
          v[0] = x;
        } else if (x < v[1]) {
          v[2] = v[1];
          v[1] = x;
        } else {
          v[2] = x;
        }
      } else {
        if (x < v[3]) {
          v[4] = v[3];
          v[3] = x;
        } else {
          v[4] = x;
        }
        high = false;
      }
    } else {
      if (v[2] < x) {
        v[0] = v[1];
        v[1] = v[2];
        if (v[4] < x) {
          v[2] = v[3];
          v[3] = v[4];
          v[4] = x;
        } else if (v[3] < x) {
          v[2] = v[3];
          v[3] = x;
        } else {
          v[2] = x;
        }
      } else {
        if (v[1] < x) {
          v[0] = v[1];
          v[1] = x;
        } else {
          v[0] = x;
        }
        high = true;
      }
    }
  }
};

}  // namespace px::laz
