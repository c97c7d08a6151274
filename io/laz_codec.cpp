#include "io/laz_codec.h"

#include "core/status.h"

namespace px::laz {

// Models of more symbols than this decode through a table (LASzip: 16). Below 17 symbols
// LASzip bisects with products, a branch a level the predictor mostly misses; the table
// costs a division instead and brackets the symbol the same way (below): the same symbols,
// 15% fewer mispredicted branches on autzen_trim (callgrind --branch-sim: 22.0 -> 18.8 a
// point) and 1.5% fewer instructions; the format-8 survey's, whose layered items have few
// small models, unchanged.
constexpr std::uint32_t kTableAbove = 2;

std::uint32_t* Arena::take(std::size_t words) {
  if (used_ + words > capacity_) {
    const std::size_t block = words > 16384 ? words : 16384;  // 64 KiB blocks: a chunk's models take a few
    blocks_.push_back(std::make_unique<std::uint32_t[]>(block));
    used_ = 0;
    capacity_ = block;
  }
  std::uint32_t* p = blocks_.back().get() + used_;
  used_ += words;
  return p;
}

void BitModel::update() {
  if ((bit_count += update_cycle) > kBitMaxCount) {
    bit_count = (bit_count + 1) >> 1;
    bit_0_count = (bit_0_count + 1) >> 1;
    if (bit_0_count == bit_count) ++bit_count;
  }
  const std::uint32_t scale = 0x80000000u / bit_count;
  bit_0_prob = (bit_0_count * scale) >> (31 - kBitShift);
  update_cycle = (5 * update_cycle) >> 2;
  if (update_cycle > 64) update_cycle = 64;
  until_update = update_cycle;
}

void SymbolModel::init(std::uint32_t n, Arena& arena) {
  PX_ASSERT(n >= 2 && n <= 2048);
  if (!distribution) {
    symbols = n;
    last_symbol = n - 1;
    std::uint32_t words = 2 * n;
    if (n > kTableAbove) {
      // LASzip's table has 2^b entries for the least b >= 3 with n <= 2^(b+2); ours has four
      // times as many. The table only brackets the symbol (the distribution decides it, so the
      // symbols are the same), and a finer one leaves the bisection less to do: a tenth faster
      // (laz_records, CPU time, autzen_trim 3.05 -> 3.36 M points/s, the format-8 survey 3.12
      // -> 3.42 M), a fifth fewer branch mispredictions (callgrind).
      std::uint32_t table_bits = 3;
      while (n > (1u << (table_bits + 2))) ++table_bits;
      table_bits += 2;
      table_size = 1u << table_bits;
      table_shift = kSymShift - table_bits;
      words += table_size + 2;
    }
    distribution = arena.take(words);
    counts = distribution + n;
    table = n > kTableAbove ? counts + n : nullptr;
  }
  PX_ASSERT(symbols == n);
  total_count = 0;
  update_cycle = n;
  for (std::uint32_t k = 0; k < n; ++k) counts[k] = 1;
  update();
  until_update = update_cycle = (n + 6) >> 1;
}

void SymbolModel::update() {
  if ((total_count += update_cycle) > kSymMaxCount) {
    total_count = 0;
    for (std::uint32_t k = 0; k < symbols; ++k) total_count += (counts[k] = (counts[k] + 1) >> 1);
  }
  const std::uint32_t scale = 0x80000000u / total_count;
  std::uint32_t sum = 0;
  if (!table) {
    for (std::uint32_t k = 0; k < symbols; ++k) {
      distribution[k] = (scale * sum) >> (31 - kSymShift);
      sum += counts[k];
    }
  } else {
    // table[t] = the last symbol whose distribution value lies below t << table_shift.
    std::uint32_t s = 0;
    for (std::uint32_t k = 0; k < symbols; ++k) {
      distribution[k] = (scale * sum) >> (31 - kSymShift);
      sum += counts[k];
      const std::uint32_t w = distribution[k] >> table_shift;
      while (s < w) table[++s] = k - 1;
    }
    table[0] = 0;
    while (s <= table_size) table[++s] = symbols - 1;
  }
  update_cycle = (5 * update_cycle) >> 2;
  const std::uint32_t max_cycle = (symbols + 6) << 3;
  if (update_cycle > max_cycle) update_cycle = max_cycle;
  until_update = update_cycle;
}

void IntegerCoder::init(std::uint32_t bits, std::uint32_t contexts, Arena& arena, std::uint32_t bits_high) {
  PX_ASSERT(bits >= 1 && bits <= 32 && contexts >= 1 && contexts <= kMaxContexts);
  arena_ = &arena;
  bits_high_ = bits_high;
  if (bits < 32) {
    corr_bits_ = bits;
    range_ = 1u << bits;
    corr_min_ = -std::int32_t(range_ / 2);
  } else {
    corr_bits_ = 32;
    range_ = 0;
    corr_min_ = INT32_MIN;
  }
  k_ = 0;
  for (auto& m : bits_) m = SymbolModel{};
  for (auto& m : correctors_) m = SymbolModel{};
  corrector0_ = BitModel{};
}

}  // namespace px::laz
