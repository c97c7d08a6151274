// The LAZ container: the LASzip VLR (which items a record holds, how they are compressed, the
// chunk size) and the chunk table (where each chunk starts, and for variable chunks how many
// points it holds). The chunks themselves are decoded by laz_pointwise.cpp and laz_layered.cpp.
#include "io/laz.h"

#include <cstring>

#include "io/laz_codec.h"
#include "io/laz_internal.h"

namespace px {
namespace {

using laz::chunk_error;

template <typename T>
T load(const char* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

constexpr std::size_t kVlrHeader = 54;       // reserved, user id [16], record id, length, description [32]
constexpr std::size_t kLaszipVlrFixed = 34;  // the LASzip VLR's fields before its item list
constexpr std::uint16_t kLaszipRecordId = 22204;
constexpr std::uint32_t kVariableChunks = 0xFFFFFFFFu;
// LASzip's adaptive models keep every symbol's count at 1 or more out of at most 2^15 (bits:
// 2^13), so a record after a chunk's first costs at least about 0.008 bits (POINT10 and POINT14
// alone, every field unchanged): some 1,000 records a byte. A chunk that claims more than twice
// that is refused, so that the points a file declares are backed by its bytes.
constexpr std::uint64_t kMaxPointsPerByte = 2048;

const char* item_name(std::uint16_t type) {
  switch (type) {
    case laz::kByte:
      return "BYTE";
    case laz::kPoint10:
      return "POINT10";
    case laz::kGpsTime11:
      return "GPSTIME11";
    case laz::kRgb12:
      return "RGB12";
    case laz::kWavepacket13:
      return "WAVEPACKET13";
    case laz::kPoint14:
      return "POINT14";
    case laz::kRgb14:
      return "RGB14";
    case laz::kRgbNir14:
      return "RGBNIR14";
    case laz::kWavepacket14:
      return "WAVEPACKET14";
    case laz::kByte14:
      return "BYTE14";
    default:
      return nullptr;
  }
}

std::string describe(const std::vector<LazItem>& items) {
  std::string s;
  for (const LazItem& it : items) {
    if (!s.empty()) s += ' ';
    const char* n = item_name(it.type);
    s += (n ? std::string(n) : "type " + std::to_string(it.type)) + ":" + std::to_string(it.size) + ":v" +
         std::to_string(it.version);
  }
  return s;
}

}  // namespace

StatusOr<LazDecoder> LazDecoder::open(std::span<const char> file, const LasFacts& facts, const std::string& name) {
  auto fail = [&](std::uint64_t at, const std::string& what) { return chunk_error(name, at, what); };
  const std::uint64_t size = file.size();
  if (facts.header_size > size || facts.data_offset > size || facts.data_offset < facts.header_size)
    return fail(0, "the LAS header's sizes lie outside the file");

  // The LASzip VLR among the VLRs between the header and the point data.
  std::uint64_t at = facts.header_size;
  std::uint64_t vlr_at = 0, vlr_bytes = 0;
  bool found = false;
  for (std::uint32_t i = 0; i < facts.vlr_count; ++i) {
    if (at + kVlrHeader > facts.data_offset)
      return fail(at, "VLR " + std::to_string(i) + " of " + std::to_string(facts.vlr_count) +
                          " runs past the point data offset " + std::to_string(facts.data_offset));
    const char* v = file.data() + at;
    const std::uint64_t length = load<std::uint16_t>(v + 20);
    if (at + kVlrHeader + length > facts.data_offset)
      return fail(at + 20, "VLR " + std::to_string(i) + "'s " + std::to_string(length) +
                               " bytes run past the point data offset " + std::to_string(facts.data_offset));
    const bool laszip = std::strncmp(v + 2, "laszip encoded", 16) == 0 && load<std::uint16_t>(v + 18) == kLaszipRecordId;
    if (laszip && !found) {
      found = true;
      vlr_at = at + kVlrHeader;
      vlr_bytes = length;
    }
    at += kVlrHeader + length;
  }
  if (!found)
    return fail(facts.header_size, "no LASzip VLR (user id \"laszip encoded\", record 22204) among the file's " +
                                       std::to_string(facts.vlr_count) + " VLRs: not a LAZ file LASzip wrote");
  if (vlr_bytes < kLaszipVlrFixed)
    return fail(vlr_at, "the LASzip VLR has " + std::to_string(vlr_bytes) + " bytes, fewer than its " +
                            std::to_string(kLaszipVlrFixed) + " fixed ones");

  LazDecoder d;
  d.file_ = file;
  d.name_ = name;
  d.facts_ = facts;
  const char* v = file.data() + vlr_at;
  d.compressor_ = load<std::uint16_t>(v);
  const std::uint16_t coder = load<std::uint16_t>(v + 2);
  const int major = std::uint8_t(v[4]), minor = std::uint8_t(v[5]), revision = load<std::uint16_t>(v + 6);
  d.chunk_size_ = load<std::uint32_t>(v + 12);
  const std::uint16_t item_count = load<std::uint16_t>(v + 32);
  if (kLaszipVlrFixed + 6u * item_count > vlr_bytes)
    return fail(vlr_at + 32, "the LASzip VLR lists " + std::to_string(item_count) + " items but has room for " +
                                 std::to_string((vlr_bytes - kLaszipVlrFixed) / 6));
  for (std::uint16_t i = 0; i < item_count; ++i) {
    const char* it = v + kLaszipVlrFixed + 6 * std::size_t(i);
    d.items_.push_back({load<std::uint16_t>(it), load<std::uint16_t>(it + 2), load<std::uint16_t>(it + 4)});
  }
  const std::string version = std::to_string(major) + "." + std::to_string(minor) + " r" + std::to_string(revision);
  if (d.compressor_ == 1)
    return fail(vlr_at, "LASzip " + version +
                            " point-wise compression (compressor 1, items v1, LASzip 1.x) is not supported; recompress it with "
                            "LASzip 2 or later");
  if (d.compressor_ != 2 && d.compressor_ != 3)
    return fail(vlr_at, "LASzip compressor " + std::to_string(d.compressor_) +
                            " is not one this reader knows (2: point-wise chunked, 3: layered chunked)");
  if (coder != 0) return fail(vlr_at + 2, "LASzip coder " + std::to_string(coder) + " is not the arithmetic coder (0)");
  if (d.chunk_size_ == 0) return fail(vlr_at + 12, "LASzip chunk size 0");

  // The items a record holds, in record order, must be those of its point format.
  const int f = facts.format;
  const std::string items_text = describe(d.items_);
  auto bad_items = [&](const std::string& why) {
    return fail(vlr_at + kLaszipVlrFixed, "LASzip items " + items_text + " for point format " + std::to_string(f) + ": " + why);
  };
  if (f == 4 || f == 5 || f == 9 || f == 10)
    return fail(vlr_at, "point format " + std::to_string(f) + " (with waveform packets) is not supported in LAZ");
  if (f < 0 || f > 10) return fail(vlr_at, "point format " + std::to_string(f) + " is not a LAS point format");
  const bool layered = f >= 6;
  if (layered != (d.compressor_ == 3))
    return bad_items("compressor " + std::to_string(d.compressor_) + " cannot hold point format " + std::to_string(f) +
                     " (2 holds formats 0-5, 3 formats 6-10)");
  d.gps_ = f == 1 || f == 3;
  d.color_ = (f == 2 || f == 3 || f == 7) ? 1 : f == 8 ? 2 : 0;
  std::vector<std::uint16_t> want;  // the item types, then their sizes
  std::vector<std::uint16_t> want_size;
  if (!layered) {
    want = {laz::kPoint10};
    want_size = {20};
    if (d.gps_) want.push_back(laz::kGpsTime11), want_size.push_back(8);
    if (d.color_) want.push_back(laz::kRgb12), want_size.push_back(6);
  } else {
    want = {laz::kPoint14};
    want_size = {30};
    if (d.color_ == 1) want.push_back(laz::kRgb14), want_size.push_back(6);
    if (d.color_ == 2) want.push_back(laz::kRgbNir14), want_size.push_back(8);
  }
  std::size_t base = 0;
  for (auto s : want_size) base += s;
  if (facts.record_length < base)
    return bad_items("the record length " + std::to_string(facts.record_length) + " is shorter than the format's " +
                     std::to_string(base) + " bytes");
  d.extra_ = facts.record_length - base;
  if (d.extra_) want.push_back(layered ? laz::kByte14 : laz::kByte), want_size.push_back(std::uint16_t(d.extra_));
  if (d.items_.size() != want.size()) return bad_items("expected " + std::to_string(want.size()) + " items");
  int layered_version = 0;
  for (std::size_t i = 0; i < want.size(); ++i) {
    const LazItem& it = d.items_[i];
    if (it.type != want[i] || it.size != want_size[i])
      return bad_items("item " + std::to_string(i) + " should be " + item_name(want[i]) + ":" + std::to_string(want_size[i]));
    if (!layered && it.version != 2)
      return bad_items(std::string(item_name(it.type)) + " version " + std::to_string(it.version) +
                       " (only version 2 is supported)");
    if (layered) {
      if (it.version != 3 && it.version != 4)
        return bad_items(std::string(item_name(it.type)) + " version " + std::to_string(it.version) +
                         " (versions 3 and 4 are supported)");
      // POINT14 decodes the same in both; RGB, NIR and extra bytes must agree.
      if (i > 0 && layered_version && it.version != layered_version)
        return bad_items("RGB/NIR and extra-byte items of different versions");
      if (i > 0) layered_version = it.version;
    }
  }
  d.v4_ = layered_version == 4;

  // The chunk table: its offset is the stream's first 8 bytes (or the file's last 8).
  if (facts.count == 0) return d;
  const std::uint64_t chunks_start = std::uint64_t(facts.data_offset) + 8;
  if (chunks_start > size)
    return fail(facts.data_offset, "the file ends inside the chunk table offset at the start of the point data (truncated?)");
  std::int64_t table = load<std::int64_t>(file.data() + facts.data_offset);
  std::uint64_t table_from = facts.data_offset;
  if (table == -1) {
    if (size < chunks_start + 8)
      return fail(size, "the chunk table offset should be in the file's last 8 bytes, but the file ends first");
    table_from = size - 8;
    table = load<std::int64_t>(file.data() + table_from);
  }
  if (table == std::int64_t(chunks_start))
    return fail(table_from, "the chunk table offset points at the first chunk: the writer stopped before writing the table");
  if (table < std::int64_t(chunks_start) || std::uint64_t(table) + 8 > size)
    return fail(table_from, "chunk table offset " + std::to_string(table) + " lies outside the compressed points (bytes " +
                                std::to_string(chunks_start) + " to " + std::to_string(size) + "; truncated?)");
  const std::uint64_t t = std::uint64_t(table);
  const std::uint32_t table_version = load<std::uint32_t>(file.data() + t);
  const std::uint32_t n = load<std::uint32_t>(file.data() + t + 4);
  if (table_version != 0) return fail(t, "chunk table version " + std::to_string(table_version) + " (only 0 is known)");
  const bool variable = d.chunk_size_ == kVariableChunks;
  const std::uint64_t fixed_chunks = variable ? 0 : facts.count / d.chunk_size_ + (facts.count % d.chunk_size_ != 0);
  if (!variable && n != fixed_chunks)
    return fail(t + 4, "the chunk table lists " + std::to_string(n) + " chunks, but " + std::to_string(facts.count) +
                           " points in chunks of " + std::to_string(d.chunk_size_) + " make " + std::to_string(fixed_chunks));
  // Every chunk has at least one byte (and variable ones a point) before any is allocated.
  if (n == 0 || n > t - chunks_start || (variable && n > facts.count))
    return fail(t + 4, "the chunk table lists " + std::to_string(n) + " chunks for " + std::to_string(facts.count) +
                           " points in " + std::to_string(t - chunks_start) + " bytes");

  // Its entries: chunk sizes (and point counts) coded against the previous entry's.
  laz::Arena arena;
  laz::ArithmeticDecoder dec;
  const auto* bytes = reinterpret_cast<const std::uint8_t*>(file.data());
  dec.init(bytes + t + 8, bytes + size);
  laz::IntegerDecoder ic;
  ic.init(32, 2, arena);
  d.chunks_.resize(n);
  std::uint32_t last_count = 0, last_bytes = 0;
  std::uint64_t offset = chunks_start, first = 0;
  for (std::uint32_t i = 0; i < n; ++i) {
    LazChunk& c = d.chunks_[i];
    if (variable) last_count = std::uint32_t(ic.decode(dec, std::int32_t(last_count), 0));
    last_bytes = std::uint32_t(ic.decode(dec, std::int32_t(last_bytes), 1));
    if (dec.overrun())
      return fail(size, "the chunk table at byte " + std::to_string(t) + " ends inside its entries (truncated?)");
    c.offset = offset;
    c.bytes = last_bytes;
    c.first_point = first;
    c.points = variable ? last_count : (i + 1 < n ? d.chunk_size_ : facts.count - first);
    if (c.bytes == 0 || c.offset + c.bytes > t)
      return fail(t, "chunk " + std::to_string(i) + " of the chunk table (" + std::to_string(c.bytes) + " bytes at byte " +
                         std::to_string(c.offset) + ") lies outside the compressed points, which end at the table (byte " +
                         std::to_string(t) + ")");
    if (c.points > 1 + kMaxPointsPerByte * c.bytes)
      return fail(t, "chunk " + std::to_string(i) + " claims " + std::to_string(c.points) + " points in " +
                         std::to_string(c.bytes) + " bytes, more than LASzip can code (" + std::to_string(kMaxPointsPerByte) +
                         " a byte)");
    if (c.points > facts.count - first)
      return fail(t, "the chunk table's point counts pass the header's " + std::to_string(facts.count) + " points at chunk " +
                         std::to_string(i));
    offset += c.bytes;
    first += c.points;
  }
  if (first != facts.count)
    return fail(
        t, "the chunk table's chunks hold " + std::to_string(first) + " points, the header says " + std::to_string(facts.count));
  return d;
}

Status LazDecoder::check(const LazChunk& chunk) const {
  if (chunk.offset > file_.size() || chunk.bytes > file_.size() - chunk.offset)
    return chunk_error(name_, chunk.offset,
                       "the chunk's " + std::to_string(chunk.bytes) + " bytes run past the end of the file (" +
                           std::to_string(file_.size()) + " bytes; truncated?)");
  if (chunk.points > 1 + kMaxPointsPerByte * chunk.bytes)
    return chunk_error(name_, chunk.offset,
                       "a chunk of " + std::to_string(chunk.bytes) + " bytes cannot hold " + std::to_string(chunk.points) +
                           " points (LASzip codes at most " + std::to_string(kMaxPointsPerByte) + " a byte)");
  return ok_status();
}

Status LazDecoder::decode(const LazChunk& chunk, std::span<char> out) const {
  const std::size_t R = facts_.record_length;
  if (chunk.points > out.size() / R || out.size() != chunk.points * R)
    return chunk_error(name_, chunk.offset,
                       "the output holds " + std::to_string(out.size()) + " bytes, not the chunk's " +
                           std::to_string(chunk.points) + " records of " + std::to_string(R));
  PX_RETURN_IF_ERROR(check(chunk));
  laz::RecordLayout layout;
  layout.layered = compressor_ == 3;
  layout.gps = gps_;
  layout.color = color_;
  layout.extra = extra_;
  layout.v4 = v4_;
  layout.record_length = R;
  laz::ChunkInput in;
  in.data = reinterpret_cast<const std::uint8_t*>(file_.data()) + chunk.offset;
  in.bytes = chunk.bytes;
  in.offset = chunk.offset;
  in.points = chunk.points;
  auto* o = reinterpret_cast<std::uint8_t*>(out.data());
  return layout.layered ? laz::decode_layered(layout, in, o, name_) : laz::decode_pointwise(layout, in, o, name_);
}

}  // namespace px
