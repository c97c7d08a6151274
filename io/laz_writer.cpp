// encode_laz: the LASzip VLR, the chunks, the chunk table; and the point-wise chunks of
// formats 0-3 (compressor 2, items v2): the POINT10, GPSTIME11, RGB12 and BYTE encoders, each
// mirroring its decoder in io/laz_pointwise.cpp with the same state, so that a round trip is
// exact. The layered chunks of formats 6-8 are io/laz_writer_layered.cpp's; the range encoder
// and the integer compressor io/laz_encoder.h's.
#include "io/laz_writer.h"

#include <algorithm>
#include <cstring>
#include <memory>
#include <string>

#include <tbb/parallel_for.h>

#include "io/laz_codec.h"
#include "io/laz_encoder.h"
#include "io/laz_internal.h"
#include "io/laz_items.h"

namespace px {
namespace laz {
namespace {

template <typename T>
void put(std::vector<char>& out, T v) {
  const auto* p = reinterpret_cast<const char*>(&v);
  out.insert(out.end(), p, p + sizeof v);
}

// POINT10 v2 (io/laz_pointwise.cpp's Point10, the other way).
struct Point10Encoder : Point10State<IntegerEncoder> {

  static SymbolModel& lazy(SymbolModel& m, Arena& a) {
    if (!m.ready()) m.init(256, a);
    return m;
  }

  void encode(ArithmeticEncoder& e, Arena& a, const std::uint8_t* p) {
    const std::int32_t px = load_le<std::int32_t>(p), py = load_le<std::int32_t>(p + 4), pz = load_le<std::int32_t>(p + 8);
    const std::uint16_t intensity = load_le<std::uint16_t>(p + 12), psrc = load_le<std::uint16_t>(p + 18);
    const std::uint8_t pbits = p[14], pclass = p[15], pangle = p[16], puser = p[17];
    const std::uint32_t r = pbits & 7, n = (pbits >> 3) & 7, m = kReturnMap[n][r], l = kReturnLevel[n][r];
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

// GPSTIME11 v2.
struct GpsTime11Encoder {
  GpsTimeEncoder s;
  void init(const std::uint8_t* raw, Arena& a) { s.init(load_le<std::uint64_t>(raw), true, a); }
  void encode(ArithmeticEncoder& e, const std::uint8_t* p) { s.encode(e, load_le<std::uint64_t>(p)); }
};

// RGB12 v2.
struct Rgb12Encoder {
  std::uint16_t last[3] = {0, 0, 0};
  RgbModels models;
  void init(const std::uint8_t* raw, Arena& a) {
    std::memcpy(last, raw, 6);
    models.init(a);
  }
  void encode(ArithmeticEncoder& e, const std::uint8_t* p) {
    std::uint16_t c[3];
    std::memcpy(c, p, 6);
    encode_rgb(e, models, last, c);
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

constexpr std::size_t kBase[11] = {20, 28, 26, 34, 0, 0, 30, 36, 38, 0, 0};  // formats 0-3, 6-8

bool writable(int format) { return (format >= 0 && format <= 3) || (format >= 6 && format <= 8); }

// The items of a record (type, size, version, each), in record order.
std::vector<std::uint16_t> items_of(int format, std::size_t record_length, std::uint16_t version) {
  const std::size_t extra = record_length - kBase[format];
  std::vector<std::uint16_t> items;
  if (format <= 3) {
    items = {laz::kPoint10, 20, version};
    if (format == 1 || format == 3) items.insert(items.end(), {laz::kGpsTime11, 8, version});
    if (format >= 2) items.insert(items.end(), {laz::kRgb12, 6, version});
    if (extra) items.insert(items.end(), {laz::kByte, std::uint16_t(extra), version});
  } else {
    items = {laz::kPoint14, 30, version};
    if (format == 7) items.insert(items.end(), {laz::kRgb14, 6, version});
    if (format == 8) items.insert(items.end(), {laz::kRgbNir14, 8, version});
    if (extra) items.insert(items.end(), {laz::kByte14, std::uint16_t(extra), version});
  }
  return items;
}

}  // namespace

std::size_t laszip_vlr_bytes(int format, std::size_t record_length) {
  if (!writable(format) || record_length < kBase[format]) return 0;
  return 54 + 34 + 2 * items_of(format, record_length, 0).size();
}

namespace {

constexpr std::uint32_t kVariableChunks = 0xFFFFFFFFu;  // the LASzip VLR's chunk size of variable chunks

// The format, record length and items version a writer is asked for: checked, the version
// made explicit (0: the format's default).
Status check_items(int format, std::size_t record_length, int& item_version) {
  if (!writable(format))
    return Status::error("LAZ writer: point format " + std::to_string(format) + " is not written (formats 0-3 and 6-8)");
  if (record_length < kBase[format] || record_length > 0xFFFF)
    return Status::error("LAZ writer: record length " + std::to_string(record_length) + " does not fit point format " +
                         std::to_string(format));
  const bool layered = format >= 6;
  if (item_version == 0) item_version = layered ? 3 : 2;
  if (layered ? (item_version != 3 && item_version != 4) : item_version != 2)
    return Status::error("LAZ writer: items version " + std::to_string(item_version) + " for point format " +
                         std::to_string(format) + " (2 for formats 0-3; 3 or 4 for 6-8)");
  return ok_status();
}

// The LASzip VLR: its header, then compressor, coder, version, options, chunk size, the
// special EVLRs (none), the items (format, record length and version checked).
std::vector<char> laszip_vlr(int format, std::size_t record_length, int item_version, std::uint32_t chunk_size) {
  std::vector<char> vlr;
  const std::vector<std::uint16_t> items = items_of(format, record_length, std::uint16_t(item_version));
  const std::uint16_t payload = std::uint16_t(34 + 2 * items.size());
  laz::put<std::uint16_t>(vlr, 0);
  char user[16] = "laszip encoded";
  vlr.insert(vlr.end(), user, user + 16);
  laz::put<std::uint16_t>(vlr, 22204);
  laz::put<std::uint16_t>(vlr, payload);
  char description[32] = "Parallax LAZ writer";
  vlr.insert(vlr.end(), description, description + 32);
  laz::put<std::uint16_t>(vlr, format >= 6 ? 3 : 2);  // layered chunked, or point-wise chunked
  laz::put<std::uint16_t>(vlr, 0);                     // arithmetic coder
  vlr.push_back(3), vlr.push_back(4);
  laz::put<std::uint16_t>(vlr, 3);  // the LASzip version whose format this is: 3.4 r3
  laz::put<std::uint32_t>(vlr, 0);
  laz::put<std::uint32_t>(vlr, chunk_size);
  laz::put<std::int64_t>(vlr, -1);
  laz::put<std::int64_t>(vlr, -1);
  laz::put<std::uint16_t>(vlr, std::uint16_t(items.size() / 3));
  for (std::uint16_t v : items) laz::put(vlr, v);
  return vlr;
}

// One chunk of `points` records at rec (format, record length and version checked).
void encode_one(const std::uint8_t* rec, std::uint64_t points, int format, std::size_t record_length, int item_version,
                std::vector<std::uint8_t>& out) {
  const std::size_t extra = record_length - kBase[format];
  if (format >= 6) {
    const int color = format == 7 ? 1 : format == 8 ? 2 : 0;
    laz::encode_layered_chunk(rec, points, record_length, color, extra, item_version == 4, out);
  } else {
    const bool gps = format == 1 || format == 3, rgb = format == 2 || format == 3;
    laz::encode_chunk(rec, points, record_length, gps, rgb, extra, out);
  }
}

// The chunk table after the chunks: version 0, the count, then each chunk's bytes (and for
// variable chunks its points first), each coded against the previous one's.
void put_chunk_table(std::vector<char>& out, std::span<const std::uint64_t> chunk_points,
                     std::span<const std::uint64_t> chunk_bytes, bool variable) {
  const std::size_t chunks = chunk_bytes.size();
  laz::put<std::uint32_t>(out, 0);
  laz::put<std::uint32_t>(out, std::uint32_t(chunks));
  if (chunks == 0) return;
  std::vector<std::uint8_t> table;
  laz::Arena arena;
  laz::ArithmeticEncoder e(table);
  laz::IntegerEncoder ic;
  ic.init(32, 2, arena);
  for (std::size_t i = 0; i < chunks; ++i) {
    if (variable) ic.encode(e, i ? std::int32_t(chunk_points[i - 1]) : 0, std::int32_t(chunk_points[i]), 0);
    ic.encode(e, i ? std::int32_t(chunk_bytes[i - 1]) : 0, std::int32_t(chunk_bytes[i]), 1);
  }
  e.done();
  out.insert(out.end(), table.begin(), table.end());
}

// encode_laz and encode_laz_variable: chunk i holds chunk_points[i] records after chunk i - 1's;
// chunk_size is the VLR's (kVariableChunks: the table lists each chunk's points too).
StatusOr<LazOutput> encode_chunks(std::span<const char> records, int format, std::size_t record_length, std::uint64_t data_offset,
                                  std::span<const std::uint64_t> chunk_points, std::uint32_t chunk_size, int item_version) {
  PX_RETURN_IF_ERROR(check_items(format, record_length, item_version));
  if (records.size() % record_length != 0)
    return Status::error("LAZ writer: " + std::to_string(records.size()) + " bytes are not whole records of " +
                         std::to_string(record_length));
  const bool variable = chunk_size == kVariableChunks;
  const std::uint64_t count = records.size() / record_length;
  std::vector<std::uint64_t> first(chunk_points.size());  // each chunk's first record
  std::uint64_t total = 0;
  for (std::size_t c = 0; c < chunk_points.size(); ++c) {
    if (chunk_points[c] == 0 || chunk_points[c] > 0xFFFFFFFFu)
      return Status::error("LAZ writer: chunk " + std::to_string(c) + " of " + std::to_string(chunk_points[c]) +
                           " points (1 to 2^32 - 1)");
    first[c] = total;
    total += chunk_points[c];
  }
  if (total != count)
    return Status::error("LAZ writer: the chunks hold " + std::to_string(total) + " points, the records " + std::to_string(count));

  LazOutput o;
  o.vlr = laszip_vlr(format, record_length, item_version, chunk_size);
  // The chunks (independent: encoded in parallel, each into its own bytes), then the table of
  // their sizes, and for variable chunks their points (each coded against the previous one's).
  const auto* rec = reinterpret_cast<const std::uint8_t*>(records.data());
  const std::size_t chunks = chunk_points.size();
  std::vector<std::vector<std::uint8_t>> coded(chunks);
  tbb::parallel_for(std::size_t(0), chunks, [&](std::size_t c) {
    encode_one(rec + first[c] * record_length, chunk_points[c], format, record_length, item_version, coded[c]);
  });
  std::uint64_t stream = 0;
  for (const std::vector<std::uint8_t>& c : coded) {
    if (c.size() > 0xFFFFFFFFu) return Status::error("LAZ writer: a chunk of more than 4 GiB");
    o.chunk_bytes.push_back(c.size());
    stream += c.size();
  }
  laz::put<std::int64_t>(o.points, std::int64_t(data_offset + 8 + stream));
  o.points.reserve(std::size_t(stream) + 8 * chunks + 64);
  for (std::vector<std::uint8_t>& c : coded) {
    o.points.insert(o.points.end(), c.begin(), c.end());
    std::vector<std::uint8_t>().swap(c);
  }
  put_chunk_table(o.points, chunk_points, o.chunk_bytes, variable);
  return o;
}

}  // namespace

StatusOr<LazOutput> encode_laz(std::span<const char> records, int format, std::size_t record_length, std::uint64_t data_offset,
                               std::uint32_t chunk_size, int item_version) {
  if (chunk_size == 0 || chunk_size == kVariableChunks) return Status::error("LAZ writer: chunk size must be 1 to 2^32 - 2 points");
  const std::uint64_t count = record_length ? records.size() / record_length : 0;
  std::vector<std::uint64_t> sizes(std::size_t((count + chunk_size - 1) / chunk_size), chunk_size);
  if (!sizes.empty()) sizes.back() = count - (sizes.size() - 1) * std::uint64_t(chunk_size);
  return encode_chunks(records, format, record_length, data_offset, sizes, chunk_size, item_version);
}

StatusOr<LazOutput> encode_laz_variable(std::span<const char> records, int format, std::size_t record_length,
                                        std::uint64_t data_offset, std::span<const std::uint64_t> chunk_points, int item_version) {
  return encode_chunks(records, format, record_length, data_offset, chunk_points, kVariableChunks, item_version);
}

StatusOr<std::vector<char>> laszip_vlr_variable(int format, std::size_t record_length, int item_version) {
  PX_RETURN_IF_ERROR(check_items(format, record_length, item_version));
  return laszip_vlr(format, record_length, item_version, kVariableChunks);
}

StatusOr<std::vector<std::uint8_t>> encode_laz_chunk(std::span<const char> records, int format, std::size_t record_length,
                                                     int item_version) {
  PX_RETURN_IF_ERROR(check_items(format, record_length, item_version));
  if (records.empty() || records.size() % record_length != 0)
    return Status::error("LAZ writer: a chunk of " + std::to_string(records.size()) + " bytes is not whole records of " +
                         std::to_string(record_length) + " (at least one)");
  std::vector<std::uint8_t> out;
  encode_one(reinterpret_cast<const std::uint8_t*>(records.data()), records.size() / record_length, format, record_length,
             item_version, out);
  return out;
}

std::vector<char> laz_variable_chunk_table(std::span<const std::uint64_t> chunk_points, std::span<const std::uint64_t> chunk_bytes) {
  std::vector<char> out;
  put_chunk_table(out, chunk_points, chunk_bytes, true);
  return out;
}

}  // namespace px
