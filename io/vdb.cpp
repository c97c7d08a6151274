#include "io/vdb.h"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <istream>
#include <mutex>
#include <new>
#include <ostream>
#include <streambuf>

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <openvdb/io/Stream.h>
#include <tbb/global_control.h>
#include <openvdb/openvdb.h>
#include <openvdb/points/PointConversion.h>
#include <openvdb/points/PointCount.h>
#include <openvdb/points/PointDataGrid.h>

#include "io/file_io.h"
#include "io/vdb_internal.h"

namespace px {
namespace {

namespace vdb = openvdb;
namespace vp = openvdb::points;

void initialize_vdb() {
  static std::once_flag once;
  std::call_once(once, [] { vdb::initialize(); });
}

// The file's bytes as an input stream (libopenvdb reads std::istream), seekable.
class SpanBuffer final : public std::streambuf {
 public:
  explicit SpanBuffer(std::span<const char> bytes) {
    char* p = const_cast<char*>(bytes.data());  // never written: this buffer only reads
    setg(p, p, p + bytes.size());
  }

 protected:
  pos_type seekoff(off_type off, std::ios_base::seekdir dir, std::ios_base::openmode) override {
    const off_type base = dir == std::ios_base::beg ? 0 : dir == std::ios_base::cur ? gptr() - eback() : egptr() - eback();
    const off_type to = base + off;
    if (to < 0 || to > egptr() - eback()) return pos_type(off_type(-1));
    setg(eback(), eback() + to, egptr());
    return pos_type(to);
  }
  pos_type seekpos(pos_type pos, std::ios_base::openmode which) override {
    return seekoff(off_type(pos), std::ios_base::beg, which);
  }
};

// An output stream into a C FILE (write_file_atomic's temporary file).
class FileBuffer final : public std::streambuf {
 public:
  explicit FileBuffer(std::FILE* f) : f_(f) {}

 protected:
  int_type overflow(int_type c) override {
    if (traits_type::eq_int_type(c, traits_type::eof())) return traits_type::not_eof(c);
    const char ch = traits_type::to_char_type(c);
    return std::fwrite(&ch, 1, 1, f_) == 1 ? c : traits_type::eof();
  }
  std::streamsize xsputn(const char* s, std::streamsize n) override {
    return std::streamsize(std::fwrite(s, 1, std::size_t(n), f_));
  }

 private:
  std::FILE* f_;
};

Axis axis_of(const std::string& s) { return s == "x" ? Axis::X : s == "z" ? Axis::Z : Axis::Y; }
const char* axis_name(Axis a) { return a == Axis::X ? "x" : a == Axis::Z ? "z" : "y"; }

std::uint8_t to_byte(double c) {
  if (!(c > 0)) return 0;  // NaN too
  return c >= 1 ? 255 : std::uint8_t(std::lround(c * 255.0));
}

// Reads one attribute of a leaf by value type T, or nothing when the leaf lacks it.
template <typename T>
std::unique_ptr<vp::AttributeHandle<T>> handle_of(const vp::PointDataTree::LeafNodeType& leaf, const char* name) {
  const std::size_t i = leaf.attributeSet().find(name);
  if (i == vp::AttributeSet::INVALID_POS) return nullptr;
  return std::make_unique<vp::AttributeHandle<T>>(leaf.constAttributeArray(i));
}

struct Reader {
  PointCloud cloud;
  bool have_origin = false;
  bool color = false, intensity = false;

  // Appends the points of one grid; an error names what is wrong with it.
  Status add(const vp::PointDataGrid& grid, const std::string& what) {
    const vdb::math::Transform& xform = grid.transform();
    for (auto leaf = grid.constTree().cbeginLeaf(); leaf; ++leaf) {
      const vp::AttributeSet::Descriptor& desc = leaf->attributeSet().descriptor();
      const std::size_t p_index = desc.find("P");
      if (p_index == vp::AttributeSet::INVALID_POS) return Status::error(what + " has no \"P\" (position) attribute");
      if (desc.valueType(p_index) != vdb::typeNameAsString<vdb::Vec3f>())
        return Status::error(what + ": \"P\" is " + desc.valueType(p_index) + ", not vec3s");
      vp::AttributeHandle<vdb::Vec3f> position(leaf->constAttributeArray(p_index));
      std::unique_ptr<vp::AttributeHandle<vdb::Vec3f>> cd;
      std::unique_ptr<vp::AttributeHandle<vdb::Vec3d>> cd_double;
      const std::size_t cd_index = desc.find("Cd");
      if (cd_index != vp::AttributeSet::INVALID_POS) {
        if (desc.valueType(cd_index) == vdb::typeNameAsString<vdb::Vec3f>()) cd = handle_of<vdb::Vec3f>(*leaf, "Cd");
        else if (desc.valueType(cd_index) == vdb::typeNameAsString<vdb::Vec3d>()) cd_double = handle_of<vdb::Vec3d>(*leaf, "Cd");
      }
      std::unique_ptr<vp::AttributeHandle<float>> level;
      const std::size_t i_index = desc.find("intensity");
      if (i_index != vp::AttributeSet::INVALID_POS && desc.valueType(i_index) == vdb::typeNameAsString<float>())
        level = handle_of<float>(*leaf, "intensity");
      if (cloud.size() == 0 && !have_origin) { color = cd || cd_double; intensity = bool(level); }
      // Every point index a voxel names must lie inside every array read.
      vdb::Index end = vdb::Index(position.size());
      if (cd) end = std::min(end, vdb::Index(cd->size()));
      if (cd_double) end = std::min(end, vdb::Index(cd_double->size()));
      if (level) end = std::min(end, vdb::Index(level->size()));
      for (auto v = leaf->cbeginValueAll(); v; ++v)
        if (*v > end) return Status::error(what + ": a voxel at " + v.getCoord().asVec3i().str() + " names point " +
                                           std::to_string(*v) + " past its attribute arrays (" + std::to_string(end) + ")");
      for (auto it = leaf->beginIndexOn(); it; ++it) {
        const vdb::Vec3d world = xform.indexToWorld(vdb::Vec3d(position.get(*it)) + it.getCoord().asVec3d());
        if (!std::isfinite(world.x()) || !std::isfinite(world.y()) || !std::isfinite(world.z())) {
          ++cloud.dropped;
          continue;
        }
        if (!have_origin) {
          cloud.origin = {world.x(), world.y(), world.z()};
          have_origin = true;
        }
        cloud.push(float(world.x() - cloud.origin[0]), float(world.y() - cloud.origin[1]), float(world.z() - cloud.origin[2]));
        if (color) {
          const vdb::Vec3d c = cd ? vdb::Vec3d(cd->get(*it)) : cd_double ? cd_double->get(*it) : vdb::Vec3d(0);
          cloud.color.push_back(pack_rgba(to_byte(c.x()), to_byte(c.y()), to_byte(c.z())));
        }
        if (intensity) cloud.intensity.push_back(level ? level->get(*it) : 0.0f);
      }
    }
    return ok_status();
  }
};

// The parse itself, in this process.
StatusOr<PointCloud> parse_here(std::span<const char> bytes, const std::string& name) {
  initialize_vdb();
  try {
    SpanBuffer buffer(bytes);
    std::istream in(&buffer);
    // A read past the end throws rather than leaving libopenvdb with zeros to trust.
    in.exceptions(std::ios::failbit | std::ios::badbit | std::ios::eofbit);
    vdb::io::Stream stream(in, /*delayLoad=*/false);
    const vdb::GridPtrVecPtr grids = stream.getGrids();
    Reader reader;
    int point_grids = 0;
    std::string others;
    for (const vdb::GridBase::Ptr& base : *grids) {
      const std::string what = name + ": grid \"" + base->getName() + "\"";
      const vp::PointDataGrid::Ptr grid = vdb::gridPtrCast<vp::PointDataGrid>(base);
      if (!grid) {
        others += (others.empty() ? "" : ", ") + base->type();
        continue;
      }
      ++point_grids;
      if (point_grids == 1) {
        const vdb::StringMetadata::ConstPtr up = base->getMetadata<vdb::StringMetadata>("parallax_up");
        reader.cloud.up = up ? axis_of(up->value()) : Axis::Y;
      }
      PX_RETURN_IF_ERROR(reader.add(*grid, what));
    }
    if (point_grids == 0)
      return Status::error(name + ": holds no point grid (OpenVDB PointDataGrid)" + (others.empty() ? "" : "; it holds " + others));
    reader.cloud.has_file_color = reader.color;
    return std::move(reader.cloud);
  } catch (const std::bad_alloc&) {
    return Status::error(name + ": a count in the file asks for more memory than there is (a corrupt file?)");
  } catch (const std::ios_base::failure&) {
    return Status::error(name + ": the file ends inside OpenVDB data (truncated?)");
  } catch (const std::exception& e) {
    return Status::error(name + ": not a readable OpenVDB file (" + std::string(e.what()) + ")");
  }
}

// The parse in a child process, its cloud sent back through a pipe: libopenvdb trusts the
// sizes a file gives (a flipped byte in a leaf's buffer count overruns the heap), and no
// check here short of a second VDB parser could catch every such byte, so whatever a corrupt
// file does to libopenvdb stays in the child, and the parent reports it as one line. fork()
// copies page tables only; the pipe costs about 0.1 s per 10 M points.
bool write_all(int fd, const void* data, std::size_t n) {
  const char* p = static_cast<const char*>(data);
  while (n > 0) {
    const ssize_t w = ::write(fd, p, n);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    p += w;
    n -= std::size_t(w);
  }
  return true;
}
bool read_all(int fd, void* data, std::size_t n) {
  char* p = static_cast<char*>(data);
  while (n > 0) {
    const ssize_t r = ::read(fd, p, n);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return false;
    p += r;
    n -= std::size_t(r);
  }
  return true;
}

// What the child sends: a fixed head, then the message (an error) or the arrays.
struct Reply {
  std::uint8_t ok = 0, up = 1, has_file_color = 0, color = 0, intensity = 0;
  std::uint64_t points = 0, dropped = 0, message_bytes = 0;
  double origin[3] = {0, 0, 0};
};

}  // namespace

namespace vdb_detail {

bool send_reply(int fd, const StatusOr<PointCloud>& parsed) {
  Reply r;
  if (!parsed.ok()) {
    const std::string& m = parsed.status().message();
    r.message_bytes = m.size();
    return write_all(fd, &r, sizeof r) && write_all(fd, m.data(), m.size());
  }
  const PointCloud& c = parsed.value();
  r.ok = 1;
  r.up = std::uint8_t(c.up);
  r.has_file_color = c.has_file_color;
  r.color = !c.color.empty();
  r.intensity = !c.intensity.empty();
  r.points = c.size();
  r.dropped = c.dropped;
  std::copy(c.origin.begin(), c.origin.end(), r.origin);
  const std::size_t n = c.size();
  return write_all(fd, &r, sizeof r) && write_all(fd, c.x.data(), n * 4) && write_all(fd, c.y.data(), n * 4) &&
         write_all(fd, c.z.data(), n * 4) && (!r.color || write_all(fd, c.color.data(), n * 4)) &&
         (!r.intensity || write_all(fd, c.intensity.data(), n * 4));
}

StatusOr<PointCloud> receive_reply(int fd) {
  Reply r;
  if (!read_all(fd, &r, sizeof r)) return Status::error("");
  if (!r.ok) {
    if (r.message_bytes > 4096) return Status::error("");
    std::string m(r.message_bytes, '\0');
    if (!read_all(fd, m.data(), m.size())) return Status::error("");
    return Status::error(m);
  }
  PointCloud c;
  std::copy(r.origin, r.origin + 3, c.origin.begin());
  c.up = Axis(std::min<std::uint8_t>(r.up, 2));
  c.has_file_color = r.has_file_color;
  c.dropped = r.dropped;
  // The count is the child's word, and a child that libopenvdb left corrupt may say anything
  // (fuzz_vdb_reply): x comes in a block at a time, so what is allocated is what arrived;
  // the other arrays, each as long as x, once x is in.
  const std::size_t n = r.points;
  constexpr std::size_t kBlock = std::size_t(1) << 16;  // points, 256 KiB of x
  while (c.x.size() < n) {
    const std::size_t at = c.x.size(), m = std::min(kBlock, n - at);
    c.x.resize(at + m);
    if (!read_all(fd, c.x.data() + at, m * 4)) return Status::error("");
  }
  reserve_points(c, n, r.color);
  c.y.resize(n); c.z.resize(n);
  if (r.color) c.color.resize(n);
  if (r.intensity) c.intensity.resize(n);
  if (!read_all(fd, c.y.data(), n * 4) || !read_all(fd, c.z.data(), n * 4) ||
      (r.color && !read_all(fd, c.color.data(), n * 4)) || (r.intensity && !read_all(fd, c.intensity.data(), n * 4)))
    return Status::error("");
  return c;
}

}  // namespace vdb_detail

namespace {

[[noreturn]] void child(int fd, std::span<const char> bytes, const std::string& name) {
  // libopenvdb's own warnings about a corrupt file are not for the user: the parent's one
  // line says what was wrong.
  if (const int null = ::open("/dev/null", O_WRONLY | O_CLOEXEC); null >= 0) ::dup2(null, STDERR_FILENO);
  // TBB's worker threads stayed in the parent: this process parses on its own thread.
  const tbb::global_control one_thread(tbb::global_control::max_allowed_parallelism, 1);
  const bool sent = vdb_detail::send_reply(fd, parse_here(bytes, name));
  ::_exit(sent ? 0 : 1);  // no atexit handlers, no flushing the parent's stdio buffers twice
}

}  // namespace

StatusOr<PointCloud> parse_vdb(std::span<const char> bytes, const std::string& name) {
  initialize_vdb();  // once, here: not again in every child
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) return Status::error(name + ": cannot make a pipe to read it (" + std::strerror(errno) + ")");
  std::fflush(nullptr);  // nothing buffered is written twice
  const pid_t pid = ::fork();
  if (pid < 0) {
    const int e = errno;
    ::close(fds[0]);
    ::close(fds[1]);
    return Status::error(name + ": cannot start the process that reads it (" + std::strerror(e) + ")");
  }
  if (pid == 0) {
    ::close(fds[0]);
    child(fds[1], bytes, name);
  }
  ::close(fds[1]);
  StatusOr<PointCloud> got = vdb_detail::receive_reply(fds[0]);
  ::close(fds[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (WIFSIGNALED(status))
    return Status::error(name + ": libopenvdb failed on it (" + std::string(strsignal(WTERMSIG(status))) +
                         "): a corrupt OpenVDB file");
  if (!got.ok() && got.status().message().empty())
    return Status::error(name + ": the OpenVDB reader ended without its points (exit " +
                         std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) + ")");
  return got;
}

Status write_vdb(const std::string& path, const PointCloud& cloud) {
  initialize_vdb();
  const std::size_t n = cloud.size();
  const bool color = cloud.color.size() == n && n > 0;
  const bool intensity = cloud.intensity.size() == n && n > 0;
  try {
    std::vector<vdb::Vec3f> positions(n);
    for (std::size_t i = 0; i < n; ++i) positions[i] = vdb::Vec3f(cloud.x[i], cloud.y[i], cloud.z[i]);
    const vp::PointAttributeVector<vdb::Vec3f> position_list(positions);
    // About 8 points a voxel (OpenVDB's measure over the occupied voxels); a degenerate
    // cloud (one point, or all in one place) gets a unit voxel.
    float voxel = n > 1 ? vp::computeVoxelSize(position_list, 8) : 1.0f;
    if (!(voxel > 0) || !std::isfinite(voxel)) voxel = 1.0f;
    const vdb::math::Transform::Ptr xform = vdb::math::Transform::createLinearTransform(voxel);
    const vdb::tools::PointIndexGrid::Ptr index = vdb::tools::createPointIndexGrid<vdb::tools::PointIndexGrid>(position_list, *xform);
    vp::PointDataGrid::Ptr grid = vp::createPointDataGrid<vp::NullCodec, vp::PointDataGrid>(*index, position_list, *xform);
    if (color) {
      std::vector<vdb::Vec3f> cd(n);
      for (std::size_t i = 0; i < n; ++i)
        cd[i] = vdb::Vec3f(red(cloud.color[i]), green(cloud.color[i]), blue(cloud.color[i])) / 255.0f;
      vp::appendAttribute<vdb::Vec3f>(grid->tree(), "Cd");
      vp::populateAttribute<vp::PointDataTree, vdb::tools::PointIndexTree, vp::PointAttributeVector<vdb::Vec3f>>(
          grid->tree(), index->tree(), "Cd", vp::PointAttributeVector<vdb::Vec3f>(cd));
    }
    if (intensity) {
      vp::appendAttribute<float>(grid->tree(), "intensity");
      vp::populateAttribute<vp::PointDataTree, vdb::tools::PointIndexTree, vp::PointAttributeVector<float>>(
          grid->tree(), index->tree(), "intensity", vp::PointAttributeVector<float>(cloud.intensity));
    }
    // The origin goes into the transform: world = origin + voxel x index, in double.
    vdb::math::Transform::Ptr placed = xform->copy();
    placed->postTranslate(vdb::Vec3d(cloud.origin[0], cloud.origin[1], cloud.origin[2]));
    grid->setTransform(placed);
    grid->setName("points");
    grid->insertMeta("parallax_up", vdb::StringMetadata(axis_name(cloud.up)));
    const vdb::GridCPtrVec grids{grid};
    return write_file_atomic(path, [&](std::FILE* f) -> Status {
      // Nothing may throw through write_file_atomic: it removes the partial file on an error.
      try {
        FileBuffer buffer(f);
        std::ostream out(&buffer);
        vdb::io::Stream(out).write(grids);
        out.flush();
        return out ? ok_status() : Status::error(path + ": cannot write the OpenVDB data");
      } catch (const std::exception& e) {
        return Status::error(path + ": cannot write as OpenVDB points (" + std::string(e.what()) + ")");
      }
    });
  } catch (const std::exception& e) {
    return Status::error(path + ": cannot write as OpenVDB points (" + std::string(e.what()) + ")");
  }
}

}  // namespace px
