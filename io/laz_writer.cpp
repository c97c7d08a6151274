// LASzip's encoder for point formats 0-3 (compressor 2, items v2): the range encoder, the
// integer compressor, the POINT10, GPSTIME11, RGB12 and BYTE item encoders, the chunks, the
// chunk table and the LASzip VLR. Each item encoder mirrors its decoder in
// io/laz_pointwise.cpp and keeps the same state, so that a round trip is exact.
#include "io/laz_writer.h"

#include <algorithm>
#include <cstring>
#include <memory>
#include <string>

#include "io/laz_codec.h"
#include "io/laz_internal.h"

namespace px {
namespace laz {
namespace {

template <typename T>
T load(const std::uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
template <typename T>
void put(std::vector<char>& out, T v) {
  const auto* p = reinterpret_cast<const char*>(&v);
  out.insert(out.end(), p, p + sizeof v);
}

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

constexpr std::uint8_t kReturnMap[8][8] = {{15, 14, 13, 12, 11, 10, 9, 8},  {14, 0, 1, 3, 6, 10, 10, 9},
                                           {13, 1, 2, 4, 7, 11, 11, 10},    {12, 3, 4, 5, 8, 12, 12, 11},
                                           {11, 6, 7, 8, 9, 13, 13, 12},    {10, 10, 11, 12, 13, 14, 14, 13},
                                           {9, 10, 11, 12, 13, 14, 15, 14}, {8, 9, 10, 11, 12, 13, 14, 15}};
constexpr std::uint8_t level(std::uint32_t n, std::uint32_t r) { return std::uint8_t(n > r ? n - r : r - n); }

// POINT10 v2 (io/laz_pointwise.cpp's Point10, the other way).
struct Point10Encoder {
  std::int32_t x = 0, y = 0, z = 0;
  std::uint16_t source = 0;
  std::uint8_t bits = 0, classification = 0, angle = 0, user = 0;
  std::uint16_t last_intensity[16] = {};
  Median5 dx_median[16], dy_median[16];
  std::int32_t last_z[8] = {};
  SymbolModel changed, angle_model[2], bits_model[256], class_model[256], user_model[256];
  IntegerEncoder ic_intensity, ic_source, ic_dx, ic_dy, ic_z;

  void init(const std::uint8_t* raw, Arena& a) {
    x = load<std::int32_t>(raw);
    y = load<std::int32_t>(raw + 4);
    z = load<std::int32_t>(raw + 8);
    bits = raw[14];
    classification = raw[15];
    angle = raw[16];
    user = raw[17];
    source = load<std::uint16_t>(raw + 18);
    changed.init(64, a);
    angle_model[0].init(256, a);
    angle_model[1].init(256, a);
    ic_intensity.init(16, 4, a);
    ic_source.init(16, 1, a);
    ic_dx.init(32, 2, a);
    ic_dy.init(32, 22, a);
    ic_z.init(32, 20, a);
  }

  static SymbolModel& lazy(SymbolModel& m, Arena& a) {
    if (!m.ready()) m.init(256, a);
    return m;
  }

  void encode(ArithmeticEncoder& e, Arena& a, const std::uint8_t* p) {
    const std::int32_t px = load<std::int32_t>(p), py = load<std::int32_t>(p + 4), pz = load<std::int32_t>(p + 8);
    const std::uint16_t intensity = load<std::uint16_t>(p + 12), psrc = load<std::uint16_t>(p + 18);
    const std::uint8_t pbits = p[14], pclass = p[15], pangle = p[16], puser = p[17];
    const std::uint32_t r = pbits & 7, n = (pbits >> 3) & 7, m = kReturnMap[n][r], l = level(n, r);
    const std::uint32_t cv = (std::uint32_t(pbits != bits) << 5) | (std::uint32_t(intensity != last_intensity[m]) << 4) |
                             (std::uint32_t(pclass != classification) << 3) | (std::uint32_t(pangle != angle) << 2) |
                             (std::uint32_t(puser != user) << 1) | std::uint32_t(psrc != source);
    e.encode_symbol(changed, cv);
    if (cv & 32) e.encode_symbol(lazy(bits_model[bits], a), pbits);
    if (cv & 16) {
      ic_intensity.encode(e, last_intensity[m], intensity, m < 3 ? m : 3);
      last_intensity[m] = intensity;
    }
    if (cv & 8) e.encode_symbol(lazy(class_model[classification], a), pclass);
    if (cv & 4) e.encode_symbol(angle_model[(pbits >> 6) & 1], std::uint8_t(pangle - angle));
    if (cv & 2) e.encode_symbol(lazy(user_model[user], a), puser);
    if (cv & 1) ic_source.encode(e, source, psrc, 0);
    const std::uint32_t single = n == 1;
    std::int32_t diff = std::int32_t(std::uint32_t(px) - std::uint32_t(x));
    ic_dx.encode(e, dx_median[m].get(), diff, single);
    dx_median[m].add(diff);
    std::uint32_t k = ic_dx.k();
    diff = std::int32_t(std::uint32_t(py) - std::uint32_t(y));
    ic_dy.encode(e, dy_median[m].get(), diff, single + (k < 20 ? k & ~1u : 20));
    dy_median[m].add(diff);
    k = (ic_dx.k() + ic_dy.k()) / 2;
    ic_z.encode(e, last_z[l], pz, single + (k < 18 ? k & ~1u : 18));
    last_z[l] = pz;
    x = px, y = py, z = pz, source = psrc, bits = pbits, classification = pclass, angle = pangle, user = puser;
  }
};

// GPSTIME11 v2: the decoder's sequences, chosen here (io/laz_items.h's GpsTimeState, the
// other way).
struct GpsTime11Encoder {
  static constexpr std::int32_t kMulti = 500, kMultiMinus = -10, kUnchanged = 511, kCodeFull = 512;
  std::uint64_t time[4] = {0, 0, 0, 0};
  std::int32_t delta[4] = {0, 0, 0, 0};
  std::int32_t extreme[4] = {0, 0, 0, 0};
  std::uint32_t last = 0, next = 0;
  SymbolModel multi_model, zero_model;
  IntegerEncoder ic;

  void init(const std::uint8_t* raw, Arena& a) {
    time[0] = load<std::uint64_t>(raw);
    multi_model.init(516, a);
    zero_model.init(6, a);
    ic.init(32, 9, a);
  }
  // The int64 difference, if it fits in 32 bits.
  static bool small(std::uint64_t a, std::uint64_t b, std::int32_t& d) {
    const std::int64_t diff = std::int64_t(a - b);
    d = std::int32_t(diff);
    return diff == std::int64_t(d);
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
  void encode(ArithmeticEncoder& e, const std::uint8_t* p) {
    const std::uint64_t t = load<std::uint64_t>(p);
    for (;;) {
      std::int32_t d;
      if (delta[last] == 0) {
        if (t == time[last]) {
          e.encode_symbol(zero_model, 0);
        } else if (small(t, time[last], d)) {
          e.encode_symbol(zero_model, 1);
          ic.encode(e, 0, d, 0);
          delta[last] = d;
          extreme[last] = 0;
          time[last] = t;
        } else {
          std::uint32_t i = 1;
          for (std::int32_t other; i < 4 && !small(t, time[(last + i) & 3], other);) ++i;
          if (i < 4) {  // it continues another sequence
            e.encode_symbol(zero_model, i + 2);
            last = (last + i) & 3;
            continue;
          }
          e.encode_symbol(zero_model, 2);
          new_sequence(e, t);
        }
        return;
      }
      if (t == time[last]) {
        e.encode_symbol(multi_model, kUnchanged);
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
      std::uint32_t i = 1;
      for (std::int32_t other; i < 4 && !small(t, time[(last + i) & 3], other);) ++i;
      if (i < 4) {
        e.encode_symbol(multi_model, std::uint32_t(kCodeFull) + i);
        last = (last + i) & 3;
        continue;
      }
      e.encode_symbol(multi_model, kCodeFull);
      new_sequence(e, t);
      return;
    }
  }
};

// RGB12 v2 (io/laz_items.h's decode_rgb, the other way).
struct Rgb12Encoder {
  std::uint16_t last[3] = {0, 0, 0};
  SymbolModel used, diff[6];
  void init(const std::uint8_t* raw, Arena& a) {
    std::memcpy(last, raw, 6);
    used.init(128, a);
    for (auto& m : diff) m.init(256, a);
  }
  void encode(ArithmeticEncoder& e, const std::uint8_t* p) {
    std::uint16_t c[3];
    std::memcpy(c, p, 6);
    auto changed = [](std::uint32_t a, std::uint32_t b, std::uint32_t mask) { return std::uint32_t(((a ^ b) & mask) != 0); };
    const std::uint32_t grey =
        changed(c[0], c[1], 0x00FF) | changed(c[0], c[2], 0x00FF) | changed(c[0], c[1], 0xFF00) | changed(c[0], c[2], 0xFF00);
    const std::uint32_t sym = changed(last[0], c[0], 0x00FF) | (changed(last[0], c[0], 0xFF00) << 1) |
                              (changed(last[1], c[1], 0x00FF) << 2) | (changed(last[1], c[1], 0xFF00) << 3) |
                              (changed(last[2], c[2], 0x00FF) << 4) | (changed(last[2], c[2], 0xFF00) << 5) | (grey << 6);
    e.encode_symbol(used, sym);
    std::int32_t diff_l = 0, diff_h = 0;
    if (sym & 1) {
      diff_l = std::int32_t(c[0] & 255) - (last[0] & 255);
      e.encode_symbol(diff[0], std::uint8_t(diff_l));
    }
    if (sym & 2) {
      diff_h = std::int32_t(c[0] >> 8) - (last[0] >> 8);
      e.encode_symbol(diff[1], std::uint8_t(diff_h));
    }
    if (sym & 64) {
      if (sym & 4) e.encode_symbol(diff[2], std::uint8_t(std::int32_t(c[1] & 255) - clamp8(diff_l + (last[1] & 255))));
      if (sym & 16) {
        diff_l = (diff_l + std::int32_t(c[1] & 255) - (last[1] & 255)) / 2;
        e.encode_symbol(diff[4], std::uint8_t(std::int32_t(c[2] & 255) - clamp8(diff_l + (last[2] & 255))));
      }
      if (sym & 8) e.encode_symbol(diff[3], std::uint8_t(std::int32_t(c[1] >> 8) - clamp8(diff_h + (last[1] >> 8))));
      if (sym & 32) {
        diff_h = (diff_h + std::int32_t(c[1] >> 8) - (last[1] >> 8)) / 2;
        e.encode_symbol(diff[5], std::uint8_t(std::int32_t(c[2] >> 8) - clamp8(diff_h + (last[2] >> 8))));
      }
    }
    std::memcpy(last, c, 6);
  }
};

// BYTE v2: each extra byte's difference to the last point's.
struct BytesEncoder {
  std::vector<std::uint8_t> last;
  std::vector<SymbolModel> models;
  void init(const std::uint8_t* raw, std::size_t n, Arena& a) {
    last.assign(raw, raw + n);
    models.assign(n, SymbolModel{});
    for (auto& m : models) m.init(256, a);
  }
  void encode(ArithmeticEncoder& e, const std::uint8_t* p) {
    for (std::size_t i = 0; i < last.size(); ++i) {
      e.encode_symbol(models[i], std::uint8_t(p[i] - last[i]));
      last[i] = p[i];
    }
  }
};

// One chunk: its first record raw, then every other record's items in one coded stream.
void encode_chunk(const std::uint8_t* rec, std::uint64_t points, std::size_t R, bool gps, bool rgb, std::size_t extra,
                  std::vector<std::uint8_t>& out) {
  out.insert(out.end(), rec, rec + R);
  auto arena = std::make_unique<Arena>();
  auto point = std::make_unique<Point10Encoder>();
  GpsTime11Encoder time;
  Rgb12Encoder color;
  BytesEncoder bytes;
  const std::size_t rgb_at = gps ? 28 : 20, bytes_at = rgb_at + (rgb ? 6 : 0);
  point->init(rec, *arena);
  if (gps) time.init(rec + 20, *arena);
  if (rgb) color.init(rec + rgb_at, *arena);
  if (extra) bytes.init(rec + bytes_at, extra, *arena);
  ArithmeticEncoder e(out);
  for (std::uint64_t i = 1; i < points; ++i) {
    const std::uint8_t* p = rec + i * R;
    point->encode(e, *arena, p);
    if (gps) time.encode(e, p + 20);
    if (rgb) color.encode(e, p + rgb_at);
    if (extra) bytes.encode(e, p + bytes_at);
  }
  e.done();
}

}  // namespace
}  // namespace laz

namespace {

// The items of a point-wise record (type, size, version, each), and the extra bytes.
std::vector<std::uint16_t> items_of(int format, std::size_t record_length) {
  static constexpr std::size_t kBase[4] = {20, 28, 26, 34};
  const std::size_t extra = record_length - kBase[format];
  std::vector<std::uint16_t> items = {laz::kPoint10, 20, 2};
  if (format == 1 || format == 3) items.insert(items.end(), {laz::kGpsTime11, 8, 2});
  if (format >= 2) items.insert(items.end(), {laz::kRgb12, 6, 2});
  if (extra) items.insert(items.end(), {laz::kByte, std::uint16_t(extra), 2});
  return items;
}

}  // namespace

std::size_t laszip_vlr_bytes(int format, std::size_t record_length) {
  if (format < 0 || format > 3) return 0;
  return 54 + 34 + 2 * items_of(format, record_length).size();
}

StatusOr<LazOutput> encode_laz(std::span<const char> records, int format, std::size_t record_length, std::uint64_t data_offset,
                               std::uint32_t chunk_size) {
  static constexpr std::size_t kBase[4] = {20, 28, 26, 34};
  if (format < 0 || format > 3)
    return Status::error("LAZ writer: point format " + std::to_string(format) + " is not written yet (formats 0-3 only)");
  if (record_length < kBase[format] || record_length > 0xFFFF)
    return Status::error("LAZ writer: record length " + std::to_string(record_length) + " does not fit point format " +
                         std::to_string(format));
  if (records.size() % record_length != 0)
    return Status::error("LAZ writer: " + std::to_string(records.size()) + " bytes are not whole records of " +
                         std::to_string(record_length));
  if (chunk_size == 0 || chunk_size == 0xFFFFFFFFu) return Status::error("LAZ writer: chunk size must be 1 to 2^32 - 2 points");
  const bool gps = format == 1 || format == 3, rgb = format >= 2;
  const std::size_t extra = record_length - kBase[format];
  const std::uint64_t count = records.size() / record_length;

  LazOutput o;
  // The LASzip VLR: its header, then compressor, coder, version, options, chunk size, the
  // special EVLRs (none), the items.
  const std::vector<std::uint16_t> items = items_of(format, record_length);
  const std::uint16_t payload = std::uint16_t(34 + 2 * items.size());
  laz::put<std::uint16_t>(o.vlr, 0);
  char user[16] = "laszip encoded";
  o.vlr.insert(o.vlr.end(), user, user + 16);
  laz::put<std::uint16_t>(o.vlr, 22204);
  laz::put<std::uint16_t>(o.vlr, payload);
  char description[32] = "Parallax LAZ writer";
  o.vlr.insert(o.vlr.end(), description, description + 32);
  laz::put<std::uint16_t>(o.vlr, 2);  // point-wise chunked
  laz::put<std::uint16_t>(o.vlr, 0);  // arithmetic coder
  o.vlr.push_back(3), o.vlr.push_back(4);
  laz::put<std::uint16_t>(o.vlr, 3);  // the LASzip version whose format this is: 3.4 r3
  laz::put<std::uint32_t>(o.vlr, 0);
  laz::put<std::uint32_t>(o.vlr, chunk_size);
  laz::put<std::int64_t>(o.vlr, -1);
  laz::put<std::int64_t>(o.vlr, -1);
  laz::put<std::uint16_t>(o.vlr, std::uint16_t(items.size() / 3));
  for (std::uint16_t v : items) laz::put(o.vlr, v);

  // The chunks, then the table of their sizes (coded against the previous size).
  std::vector<std::uint8_t> stream;
  std::vector<std::uint32_t> sizes;
  const auto* rec = reinterpret_cast<const std::uint8_t*>(records.data());
  for (std::uint64_t first = 0; first < count; first += chunk_size) {
    const std::size_t before = stream.size();
    laz::encode_chunk(rec + first * record_length, std::min<std::uint64_t>(chunk_size, count - first), record_length, gps, rgb,
                      extra, stream);
    if (stream.size() - before > 0xFFFFFFFFu) return Status::error("LAZ writer: a chunk of more than 4 GiB");
    sizes.push_back(std::uint32_t(stream.size() - before));
  }
  laz::put<std::int64_t>(o.points, std::int64_t(data_offset + 8 + stream.size()));
  o.points.insert(o.points.end(), stream.begin(), stream.end());
  laz::put<std::uint32_t>(o.points, 0);
  laz::put<std::uint32_t>(o.points, std::uint32_t(sizes.size()));
  if (!sizes.empty()) {
    std::vector<std::uint8_t> table;
    laz::Arena arena;
    laz::ArithmeticEncoder e(table);
    laz::IntegerEncoder ic;
    ic.init(32, 2, arena);
    for (std::size_t i = 0; i < sizes.size(); ++i) ic.encode(e, i ? std::int32_t(sizes[i - 1]) : 0, std::int32_t(sizes[i]), 1);
    e.done();
    o.points.insert(o.points.end(), table.begin(), table.end());
  }
  return o;
}

}  // namespace px
