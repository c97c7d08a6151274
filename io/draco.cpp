// The only translation unit that includes Draco's headers: the rest of Parallax sees draco.h.
#include "io/draco.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <exception>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include <draco/compression/config/compression_shared.h>
#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/core/decoder_buffer.h>
#include <draco/core/draco_types.h>
#include <draco/core/draco_version.h>
#include <draco/core/encoder_buffer.h>
#include <draco/core/varint_decoding.h>
#include <draco/metadata/geometry_metadata.h>
#include <draco/metadata/metadata_decoder.h>
#include <draco/point_cloud/point_cloud_builder.h>

#include "io/file_io.h"

namespace px {
namespace {

// What a header may make libdraco allocate before it reads the data behind the counts:
// 256 MiB for any file (a cloud of identical points compresses to almost nothing, and we
// must read back what we write), and beyond that 1 KiB per byte of file. Real Draco data
// takes at least about a bit per point, which decodes to some 30 bytes: 240 per file byte.
constexpr std::uint64_t kAllocFloor = std::uint64_t(256) << 20;
constexpr std::uint64_t kAllocPerFileByte = 1024;
// Rough bytes libdraco holds per edgebreaker face (corner table, traversal) and vertex.
constexpr std::uint64_t kBytesPerFace = 64, kBytesPerVertex = 32;
// The attribute metadata entry that marks a GENERIC float attribute as the splat radius.
constexpr const char* kRadiusKey = "name";
constexpr const char* kRadiusName = "radius";

std::string megabytes(std::uint64_t bytes) { return std::to_string((bytes + (1 << 20) - 1) >> 20) + " MiB"; }

// Walks the header with libdraco's own buffer and varint reader, so that what it reads is
// what the decoder will read; it only decides whether the declared counts are believable.
class HeaderCheck {
 public:
  HeaderCheck(std::span<const char> bytes, const std::string& name) : bytes_(bytes), name_(name) {}

  Status run() {
    const std::size_t n = bytes_.size();
    if (n == 0) return Status::error(name_ + ": empty file, not a Draco file");
    if (std::memcmp(bytes_.data(), "DRACO", std::min<std::size_t>(n, 5)) != 0)
      return Status::error(name_ + ": not a Draco file (does not start with \"DRACO\")");
    if (n < 11) return fail(n, "file ends inside the 11-byte Draco header (truncated)");
    const auto u8 = [&](std::size_t i) { return unsigned(std::uint8_t(bytes_[i])); };
    const unsigned major = u8(5), minor = u8(6), type = u8(7), method = u8(8);
    const unsigned flags = u8(9) | (u8(10) << 8);
    if (type > 1)
      return fail(7, "unknown Draco geometry type " + std::to_string(type) + " (0 is a point cloud, 1 a mesh)");
    mesh_ = type == 1;
    const unsigned max_major = mesh_ ? draco::kDracoMeshBitstreamVersionMajor : draco::kDracoPointCloudBitstreamVersionMajor;
    const unsigned max_minor = mesh_ ? draco::kDracoMeshBitstreamVersionMinor : draco::kDracoPointCloudBitstreamVersionMinor;
    if (major < 1 || major > max_major || (major == max_major && minor > max_minor))
      return fail(5, "Draco bitstream version " + std::to_string(major) + "." + std::to_string(minor) +
                         " is not decoded by libdraco " + draco::kDracoVersion + " (" + (mesh_ ? "meshes" : "point clouds") +
                         " up to " + std::to_string(max_major) + "." + std::to_string(max_minor) + ")");
    if (method > 1) return fail(8, "unknown Draco encoding method " + std::to_string(method));
    version_ = DRACO_BITSTREAM_VERSION(major, minor);
    buf_.Init(bytes_.data(), n, version_);
    buf_.Advance(11);
    if (version_ >= DRACO_BITSTREAM_VERSION(1, 3) && (flags & METADATA_FLAG_MASK)) {
      draco::GeometryMetadata metadata;  // bounded by the bytes: libdraco checks every count in it
      draco::MetadataDecoder decoder;
      if (!decoder.DecodeGeometryMetadata(&buf_, &metadata)) return fail(11, "corrupt or truncated Draco metadata");
      if (const draco::AttributeMetadata* r = metadata.GetAttributeMetadataByStringEntry(kRadiusKey, kRadiusName))
        radius_id_ = r->att_unique_id();
    }
    layout_.mesh = mesh_;
    layout_.sequential = method == 0;
    if (!mesh_) return check_point_cloud(method == 1);
    if (method == 1) return check_edgebreaker();
    return ok_status();  // sequential meshes: libdraco checks the face count against the bytes itself
  }
  // A point cloud's declared point count, once run() passed (0 for a mesh).
  std::uint64_t points() const { return points_; }
  // What run() saw of the header: the points and the attributes it declares.
  const DracoLayout& layout() const { return layout_; }

 private:
  std::uint64_t limit() const { return std::max(kAllocFloor, kAllocPerFileByte * std::uint64_t(bytes_.size())); }
  std::size_t at() const { return std::size_t(buf_.decoded_size()); }
  Status fail(std::size_t byte, const std::string& what) const {
    return Status::error(name_ + ": byte " + std::to_string(byte) + ": " + what);
  }
  Status truncated(const char* where) const { return fail(at(), std::string("file ends inside ") + where + " (truncated)"); }

  // A count stored as uint32 before bitstream 2.0 and as a varint since.
  bool count(std::uint32_t& v) {
    return version_ < DRACO_BITSTREAM_VERSION(2, 0) ? buf_.Decode(&v) : draco::DecodeVarint(&v, &buf_);
  }

  Status too_big(std::size_t byte, const std::string& what, std::uint64_t bytes) const {
    return fail(byte, what + " would take " + megabytes(bytes) + " to decode from a " + std::to_string(bytes_.size()) +
                          "-byte file (more than " + megabytes(limit()) + "); corrupt?");
  }

  Status check_point_cloud(bool kd_tree) {
    const std::size_t points_at = at();
    std::int32_t points = 0;
    if (!buf_.Decode(&points)) return truncated("the point count");
    if (points < 0) return fail(points_at, "negative point count " + std::to_string(points));
    points_ = std::uint64_t(points);
    layout_.points = points_;
    // Attribute descriptors of every attribute decoder, then the data. Each attribute holds
    // its values and, while decoding, as many int32 (the portable form); each decoder a
    // point-id sequence.
    std::uint8_t decoders = 0;
    if (!buf_.Decode(&decoders)) return truncated("the attribute decoder count");
    std::uint64_t per_point = 0;
    for (unsigned d = 0; d < decoders; ++d) {
      std::uint32_t attributes = 0;
      if (!count(attributes)) return truncated("the attribute count");
      if (attributes == 0) return ok_status();  // libdraco rejects it with its own message
      if (attributes > 5 * std::uint64_t(buf_.remaining_size())) return truncated("the attribute descriptors");
      per_point += 4;
      for (std::uint32_t a = 0; a < attributes; ++a) {
        std::uint8_t desc[4];  // type, data type, components, normalized
        if (!buf_.Decode(desc, 4)) return truncated("the attribute descriptors");
        std::uint32_t id = 0;
        std::uint16_t old_id = 0;
        if (!(version_ < DRACO_BITSTREAM_VERSION(1, 3) ? buf_.Decode(&old_id) : draco::DecodeVarint(&id, &buf_)))
          return truncated("the attribute descriptors");
        if (desc[1] == draco::DT_INVALID || desc[1] >= draco::DT_TYPES_COUNT) return ok_status();  // libdraco says
        note_attribute(desc, version_ < DRACO_BITSTREAM_VERSION(1, 3) ? old_id : id);
        per_point += std::uint64_t(desc[2]) * std::uint64_t(draco::DataTypeLength(draco::DataType(desc[1])) + 4);
      }
      if (!kd_tree) {  // one decoder type byte per attribute
        if (buf_.remaining_size() < std::int64_t(attributes)) return truncated("the attribute decoder types");
        buf_.Advance(attributes);
      }
    }
    if (std::uint64_t(points) * per_point > limit())
      return too_big(points_at, std::to_string(points) + " points of " + std::to_string(per_point) + " bytes",
                     std::uint64_t(points) * per_point);
    if (!kd_tree || decoders == 0) return ok_status();
    // The kd-tree coder reads its own point count, and loops over it, before it can tell
    // that it disagrees with the header's.
    if (version_ >= DRACO_BITSTREAM_VERSION(2, 3)) {
      std::uint8_t level = 0;
      std::uint32_t bit_length = 0, tree_points = 0;
      if (!buf_.Decode(&level) || !buf_.Decode(&bit_length)) return truncated("the kd-tree header");
      const std::size_t tree_at = at();
      if (!buf_.Decode(&tree_points)) return truncated("the kd-tree header");
      if (tree_points != std::uint32_t(points))
        return fail(tree_at, "the kd-tree holds " + std::to_string(tree_points) + " points but the header declares " +
                                 std::to_string(points) + " (corrupt)");
    } else {
      std::uint8_t method = 0, level = 0;
      if (!buf_.Decode(&method) || !buf_.Decode(&level)) return truncated("the kd-tree header");
      const std::size_t tree_at = at();
      std::uint32_t tree_points = 0;
      if (!buf_.Decode(&tree_points)) return truncated("the kd-tree header");
      if (std::uint64_t(tree_points) * per_point > limit())
        return too_big(tree_at, "a kd-tree of " + std::to_string(tree_points) + " points",
                       std::uint64_t(tree_points) * per_point);
    }
    return ok_status();
  }

  Status check_edgebreaker() {
    std::uint8_t traversal = 0;
    if (!buf_.Decode(&traversal)) return truncated("the edgebreaker header");
    std::uint32_t new_vertices = 0, vertices = 0, faces = 0;
    if (version_ < DRACO_BITSTREAM_VERSION(2, 2) && !count(new_vertices)) return truncated("the edgebreaker header");
    const std::size_t counts_at = at();
    if (!count(vertices) || !count(faces)) return truncated("the edgebreaker header");
    const std::uint64_t bytes = kBytesPerFace * faces + kBytesPerVertex * (std::uint64_t(vertices) + new_vertices);
    if (bytes > limit())
      return too_big(counts_at, "a mesh of " + std::to_string(faces) + " faces and " + std::to_string(vertices) + " vertices",
                     bytes);
    return ok_status();
  }

  // The attributes a stream frame carries (frame_codec.h), as encode_draco writes them.
  void note_attribute(const std::uint8_t desc[4], std::uint32_t unique_id) {
    // Compared as the file's bytes: a byte outside the enums' ranges is no value of theirs,
    // and converting it to one is undefined (UBSan's invalid enum load: fuzz_frame).
    const int type = desc[0], data = desc[1];
    if (type == draco::GeometryAttribute::POSITION && data == draco::DT_FLOAT32 && desc[2] == 3) layout_.position = true;
    if (type == draco::GeometryAttribute::COLOR && data == draco::DT_UINT8 && desc[2] == 3) layout_.color = true;
    if (type == draco::GeometryAttribute::GENERIC && data == draco::DT_FLOAT32 && desc[2] == 1 && radius_id_ == unique_id)
      layout_.radius = true;
  }

  std::span<const char> bytes_;
  const std::string& name_;
  DracoLayout layout_;
  std::optional<std::uint32_t> radius_id_;  // the attribute the metadata names as the radius
  draco::DecoderBuffer buf_;
  std::uint16_t version_ = 0;
  std::uint64_t points_ = 0;
  bool mesh_ = false;
};

double load_double(const std::uint8_t* p, draco::DataType t) {
  switch (t) {
    case draco::DT_INT8: { std::int8_t v; std::memcpy(&v, p, 1); return v; }
    case draco::DT_UINT8: return *p;
    case draco::DT_INT16: { std::int16_t v; std::memcpy(&v, p, 2); return v; }
    case draco::DT_UINT16: { std::uint16_t v; std::memcpy(&v, p, 2); return v; }
    case draco::DT_INT32: { std::int32_t v; std::memcpy(&v, p, 4); return v; }
    case draco::DT_UINT32: { std::uint32_t v; std::memcpy(&v, p, 4); return v; }
    case draco::DT_INT64: { std::int64_t v; std::memcpy(&v, p, 8); return double(v); }
    case draco::DT_UINT64: { std::uint64_t v; std::memcpy(&v, p, 8); return double(v); }
    case draco::DT_FLOAT32: { float v; std::memcpy(&v, p, 4); return v; }
    case draco::DT_FLOAT64: { double v; std::memcpy(&v, p, 8); return v; }
    case draco::DT_BOOL: return *p ? 1.0 : 0.0;
    default: return std::numeric_limits<double>::quiet_NaN();
  }
}

// An attribute's values per point, as doubles, read straight from its buffer after
// checking that every entry lies inside it (GetValue does not check).
class AttributeView {
 public:
  AttributeView(const draco::PointAttribute& a, std::size_t num_points) : a_(a), num_points_(num_points) {}

  bool valid() const {
    const std::int64_t len = draco::DataTypeLength(a_.data_type());
    if (len <= 0 || a_.byte_stride() < len * a_.num_components() || a_.byte_offset() < 0 || !a_.buffer()) return false;
    const std::uint64_t need = std::uint64_t(a_.byte_offset()) + std::uint64_t(a_.byte_stride()) * a_.size();
    if (need > a_.buffer()->data_size()) return false;
    return a_.is_mapping_identity() ? a_.size() >= num_points_ : a_.indices_map_size() >= num_points_;
  }
  // The first n components of point i; false when the point maps outside the attribute.
  bool get(std::size_t i, int n, double* out) const {
    const draco::AttributeValueIndex avi = a_.mapped_index(draco::PointIndex{std::uint32_t(i)});
    if (avi.value() >= a_.size()) return false;
    const std::uint8_t* p = a_.buffer()->data() + a_.byte_offset() + a_.byte_stride() * std::int64_t(avi.value());
    const int len = draco::DataTypeLength(a_.data_type());
    for (int k = 0; k < n; ++k) out[k] = load_double(p + k * len, a_.data_type());
    return true;
  }

 private:
  const draco::PointAttribute& a_;
  std::size_t num_points_;
};

std::uint8_t channel(double v, draco::DataType t) {
  double c = v;
  if (t == draco::DT_FLOAT32 || t == draco::DT_FLOAT64) c = v * 255.0;
  else if (t == draco::DT_UINT16) c = v / 257.0;
  if (!(c > 0.0)) return 0;
  return c >= 255.0 ? 255 : std::uint8_t(std::lround(c));
}

// The layout encode_draco writes (a stream frame): float POSITION, uint8 COLOR, float radius,
// each point its own value (identity mapping). Read straight from the attribute buffers, with
// none of the general loop's per-value type dispatch and index mapping (every frame a client
// decodes takes this path). False (out left empty) where the layout differs or a point is
// not finite; the general loop then reads it.
bool to_cloud_fast(const draco::PointAttribute& pos, const draco::PointAttribute* col, const draco::PointAttribute* rad,
                   std::size_t n, PointCloud& out) {
  const auto direct = [n](const draco::PointAttribute* a, draco::DataType t, int min_components) {
    return !a || (a->data_type() == t && a->num_components() >= min_components && a->is_mapping_identity() &&
                  a->size() >= n);
  };
  if (!direct(&pos, draco::DT_FLOAT32, 3) || !direct(col, draco::DT_UINT8, 3) || !direct(rad, draco::DT_FLOAT32, 1))
    return false;
  const auto base = [](const draco::PointAttribute* a) { return a->buffer()->data() + a->byte_offset(); };
  const std::uint8_t* p = base(&pos);
  const std::int64_t ps = pos.byte_stride();
  float first[3];
  std::memcpy(first, p, sizeof first);
  if (!std::isfinite(first[0]) || !std::isfinite(first[1]) || !std::isfinite(first[2])) return false;
  out.origin = {first[0], first[1], first[2]};
  out.x.resize(n);
  out.y.resize(n);
  out.z.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    float v[3];
    std::memcpy(v, p + ps * std::int64_t(i), sizeof v);
    if (!std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2])) {
      out = PointCloud{};
      return false;
    }
    // As the general loop computes it: the offset in double, rounded to float.
    out.x[i] = float(double(v[0]) - out.origin[0]);
    out.y[i] = float(double(v[1]) - out.origin[1]);
    out.z[i] = float(double(v[2]) - out.origin[2]);
    if (!std::isfinite(out.x[i]) || !std::isfinite(out.y[i]) || !std::isfinite(out.z[i])) {
      out = PointCloud{};  // (beyond float's range from the first point: the general loop drops it)
      return false;
    }
  }
  if (col) {
    const std::uint8_t* c = base(col);
    const std::int64_t cs = col->byte_stride();
    out.color.resize(n);
    for (std::size_t i = 0; i < n; ++i, c += cs) out.color[i] = pack_rgba(c[0], c[1], c[2]);
  }
  if (rad) {
    const std::uint8_t* r = base(rad);
    const std::int64_t rs = rad->byte_stride();
    out.radius.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      float v;
      std::memcpy(&v, r + rs * std::int64_t(i), sizeof v);
      out.radius[i] = std::isfinite(v) && v > 0 ? v : 0.0f;
    }
  }
  out.has_file_color = col != nullptr;
  return true;
}

StatusOr<PointCloud> to_cloud(const draco::PointCloud& pc, const std::string& name) {
  const std::size_t n = pc.num_points();
  const draco::PointAttribute* pos = pc.GetNamedAttribute(draco::GeometryAttribute::POSITION);
  if (!pos) return Status::error(name + ": the Draco file has no POSITION attribute");
  if (n == 0) return Status::error(name + ": the file has zero points");
  if (pos->num_components() < 3)
    return Status::error(name + ": POSITION has " + std::to_string(pos->num_components()) + " components; need 3");
  const AttributeView positions(*pos, n);
  if (!positions.valid()) return Status::error(name + ": Draco decoded an inconsistent POSITION attribute (corrupt file?)");

  const draco::PointAttribute* col = pc.GetNamedAttribute(draco::GeometryAttribute::COLOR);
  const bool color = col && (col->num_components() == 3 || col->num_components() == 4) &&
                     (col->data_type() == draco::DT_UINT8 || col->data_type() == draco::DT_UINT16 ||
                      col->data_type() == draco::DT_FLOAT32 || col->data_type() == draco::DT_FLOAT64) &&
                     AttributeView(*col, n).valid();
  const AttributeView colors(color ? *col : *pos, n);
  const int rad_id = pc.GetAttributeIdByMetadataEntry(kRadiusKey, kRadiusName);
  const draco::PointAttribute* rad = rad_id >= 0 ? pc.attribute(rad_id) : nullptr;
  const bool radius = rad && rad->num_components() == 1 && rad->data_type() == draco::DT_FLOAT32 &&
                      AttributeView(*rad, n).valid();
  const AttributeView radii(radius ? *rad : *pos, n);

  PointCloud cloud;
  if (to_cloud_fast(*pos, color ? col : nullptr, radius ? rad : nullptr, n, cloud)) return cloud;
  cloud.reserve(n);
  if (color) cloud.color.reserve(n);
  if (radius) cloud.radius.reserve(n);
  bool have_origin = false;
  for (std::size_t i = 0; i < n; ++i) {
    double p[3];
    if (!positions.get(i, 3, p))
      return Status::error(name + ": point " + std::to_string(i) + " has no position (corrupt file?)");
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) { ++cloud.dropped; continue; }
    if (!have_origin) { cloud.origin = {p[0], p[1], p[2]}; have_origin = true; }
    const float fx = float(p[0] - cloud.origin[0]), fy = float(p[1] - cloud.origin[1]), fz = float(p[2] - cloud.origin[2]);
    // Finite, but beyond float range from the origin (3e38 m): stored it would be an infinity
    // (as ply.cpp; fuzz_frame).
    if (!std::isfinite(fx) || !std::isfinite(fy) || !std::isfinite(fz)) { ++cloud.dropped; continue; }
    cloud.push(fx, fy, fz);
    if (color) {
      double c[3] = {0, 0, 0};
      colors.get(i, 3, c);
      const draco::DataType t = col->data_type();
      cloud.color.push_back(pack_rgba(channel(c[0], t), channel(c[1], t), channel(c[2], t)));
    }
    if (radius) {
      double r = 0;
      radii.get(i, 1, &r);
      cloud.radius.push_back(std::isfinite(r) && r > 0 ? float(r) : 0.0f);
    }
  }
  if (cloud.size() == 0)
    return Status::error(name + ": all " + std::to_string(cloud.dropped) + " points have NaN or infinite coordinates");
  cloud.has_file_color = color;
  return cloud;
}

}  // namespace

StatusOr<PointCloud> parse_draco(std::span<const char> bytes, const std::string& name, std::size_t expect_points) {
  HeaderCheck check(bytes, name);
  PX_RETURN_IF_ERROR(check.run());
  if (expect_points != 0 && check.points() != expect_points)
    return Status::error(name + ": the Draco data holds " + std::to_string(check.points()) + " points, not the " +
                         std::to_string(expect_points) + " declared");
  try {
    draco::DecoderBuffer buffer;
    buffer.Init(bytes.data(), bytes.size());
    draco::Decoder decoder;
    auto decoded = decoder.DecodePointCloudFromBuffer(&buffer);
    if (!decoded.ok()) return Status::error(name + ": Draco cannot decode it: " + decoded.status().error_msg_string());
    const std::unique_ptr<draco::PointCloud> pc = std::move(decoded).value();
    if (!pc) return Status::error(name + ": Draco decoded nothing");
    return to_cloud(*pc, name);
  } catch (const std::exception& e) {  // std::bad_alloc from inside libdraco
    return Status::error(name + ": decoding failed: " + e.what());
  }
}

StatusOr<DracoLayout> inspect_draco(std::span<const char> bytes, const std::string& name) {
  HeaderCheck check(bytes, name);
  PX_RETURN_IF_ERROR(check.run());
  return check.layout();
}

StatusOr<PointCloud> read_draco(const std::string& path) {
  PX_ASSIGN_OR_RETURN(std::vector<char> bytes, read_file(path));
  return parse_draco(bytes, path);
}

StatusOr<std::vector<char>> encode_draco(const PointCloud& cloud, const DracoEncoding& e, const std::string& name) {
  if (e.quant_bits < 1 || e.quant_bits > 30)
    return Status::error(name + ": Draco quantization bits must be 1..30 (got " + std::to_string(e.quant_bits) + ")");
  if (e.speed < 0 || e.speed > 10)
    return Status::error(name + ": Draco encoder speed must be 0..10 (got " + std::to_string(e.speed) + ")");
  if (e.radius && (e.radius_bits < 1 || e.radius_bits > 30))
    return Status::error(name + ": Draco radius quantization bits must be 1..30 (got " + std::to_string(e.radius_bits) + ")");
  const std::size_t n = cloud.size();
  if (n == 0) return Status::error(name + ": cannot write a cloud with zero points");
  if (n > std::size_t(std::numeric_limits<std::int32_t>::max()))
    return Status::error(name + ": " + std::to_string(n) + " points is more than a Draco file holds");
  const bool color = cloud.color.size() == n;
  const bool radius = e.radius && cloud.radius.size() == n;
  draco::EncoderBuffer out;
  try {
    draco::PointCloudBuilder builder;
    builder.Start(std::uint32_t(n));
    const int pos = builder.AddAttribute(draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32);
    const int col = color ? builder.AddAttribute(draco::GeometryAttribute::COLOR, 3, draco::DT_UINT8) : -1;
    const int rad = radius ? builder.AddAttribute(draco::GeometryAttribute::GENERIC, 1, draco::DT_FLOAT32) : -1;
    for (std::size_t i = 0; i < n; ++i) {
      const draco::PointIndex p{std::uint32_t(i)};
      const float xyz[3] = {float(cloud.origin[0] + cloud.x[i]), float(cloud.origin[1] + cloud.y[i]),
                            float(cloud.origin[2] + cloud.z[i])};
      builder.SetAttributeValueForPoint(pos, p, xyz);
      if (color) {
        const std::uint8_t rgb[3] = {red(cloud.color[i]), green(cloud.color[i]), blue(cloud.color[i])};
        builder.SetAttributeValueForPoint(col, p, rgb);
      }
      if (radius) builder.SetAttributeValueForPoint(rad, p, &cloud.radius[i]);
    }
    std::unique_ptr<draco::PointCloud> pc = builder.Finalize(false);  // no deduplication: keep every point
    if (radius) {
      // Named by metadata, so that a reader takes this GENERIC attribute (and no other) as radii.
      auto meta = std::make_unique<draco::AttributeMetadata>();
      meta->AddEntryString(kRadiusKey, kRadiusName);
      pc->AddAttributeMetadata(rad, std::move(meta));
    }
    draco::Encoder encoder;
    // Sequential coding keeps the point order (the kd-tree coder reorders the points).
    encoder.SetEncodingMethod(draco::POINT_CLOUD_SEQUENTIAL_ENCODING);
    encoder.SetSpeedOptions(e.speed, e.speed);
    encoder.SetAttributeQuantization(draco::GeometryAttribute::POSITION, e.quant_bits);
    if (radius) encoder.SetAttributeQuantization(draco::GeometryAttribute::GENERIC, e.radius_bits);
    const draco::Status s = encoder.EncodePointCloudToBuffer(*pc, &out);
    if (!s.ok()) return Status::error(name + ": Draco cannot encode the cloud: " + s.error_msg_string());
  } catch (const std::exception& ex) {
    return Status::error(name + ": encoding failed: " + ex.what());
  }
  return std::vector<char>(out.data(), out.data() + out.size());
}

Status write_draco(const std::string& path, const PointCloud& cloud, int quant_bits) {
  DracoEncoding e;
  e.quant_bits = quant_bits;
  PX_ASSIGN_OR_RETURN(const std::vector<char> bytes, encode_draco(cloud, e, path));
  return write_file_atomic(path, [&](std::FILE* f) -> Status {
    std::fwrite(bytes.data(), 1, bytes.size(), f);  // write_file_atomic checks the stream
    return ok_status();
  });
}

}  // namespace px
