// A local file cut short or changed by another program while a reader goes through its
// mapping (io/file_io.h MappedFile): a one-line error naming the file, never SIGBUS. The file
// is opened (mapped) first, then cut with ftruncate, then read: LAS, LAZ (its chunks decoded
// on TBB's threads), COPC and PLY, copies of ../shared/data/laz's files and a PLY of our own.
#include "io/file_io.h"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

#include "io/cloud_io.h"
#include "io/ply.h"
#include "support/fixtures.h"

namespace px {
namespace {

namespace fs = std::filesystem;

const std::string kLaz = PX_LAZ_DATA_DIR;

// A writable copy of a shared file in dir.
std::string copy_of(const std::string& from, const std::string& dir) {
  const std::string to = dir + "/" + fs::path(from).filename().string();
  fs::copy_file(from, to, fs::copy_options::overwrite_existing);
  fs::permissions(to, fs::perms::owner_read | fs::perms::owner_write);
  return to;
}

// Opens path, cuts it to `keep` of its bytes, then reads it: the error read_cloud gives.
std::string cut_between_open_and_read(const std::string& path, double keep) {
  StatusOr<InputFile> file = InputFile::open(path);
  EXPECT_TRUE(file.ok()) << file.status().message();
  if (!file.ok()) return "";
  fs::resize_file(path, std::uintmax_t(double(fs::file_size(path)) * keep));
  StatusOr<LoadedCloud> read = read_cloud(file.value());
  EXPECT_FALSE(read.ok()) << path << " read " << read.value().cloud.size() << " points from a file cut short";
  return read.ok() ? "" : read.status().message();
}

void expect_cut_error(const std::string& message, const std::string& path) {
  EXPECT_EQ(message.rfind(path + ": cut short while it was read (", 0), 0u) << message;
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
}

TEST(FileCutWhileRead, LasIsAOneLineErrorNamingTheFile) {
  const std::string dir = test::scratch_dir("file_cut_las");
  const std::string path = copy_of(kLaz + "/PDAL/test/data/las/autzen_trim.las", dir);  // 3.7 MB, format 3
  ASSERT_TRUE(read_cloud(path).ok()) << "whole, it reads";
  expect_cut_error(cut_between_open_and_read(path, 0.5), path);
  fs::remove_all(dir);
}

TEST(FileCutWhileRead, LazChunksDecodedInParallelAreAOneLineError) {
  const std::string dir = test::scratch_dir("file_cut_laz");
  // 697,721 points of format 8 in chunks decoded on TBB's threads: cut at 90 %, the chunk
  // table (at the file's end) is past the cut; at 50 % and 10 %, chunks too.
  const std::string shared = kLaz + "/PDAL/test/data/laz/las_with_several_extra_byte_bloc.laz";
  ASSERT_TRUE(read_cloud(copy_of(shared, dir)).ok()) << "whole, it reads";
  for (const double keep : {0.9, 0.5, 0.1}) {
    const std::string path = copy_of(shared, dir);
    expect_cut_error(cut_between_open_and_read(path, keep), path);
  }
  fs::remove_all(dir);
}

TEST(FileCutWhileRead, CopcIsAOneLineError) {
  const std::string dir = test::scratch_dir("file_cut_copc");
  const std::string path = copy_of(kLaz + "/copc.js/src/test/data/ellipsoid.copc.laz", dir);  // 100,000 points, 5 nodes
  ASSERT_TRUE(read_cloud(path).ok()) << "whole, it reads";
  expect_cut_error(cut_between_open_and_read(path, 0.5), path);
  fs::remove_all(dir);
}

TEST(FileCutWhileRead, PlyReadWholeOrInBlocksIsAOneLineError) {
  const std::string dir = test::scratch_dir("file_cut_ply");
  const std::string path = dir + "/grid.ply";
  PointCloud c;
  for (int i = 0; i < 200000; ++i) c.push(float(i % 500), float(i / 500), float(i % 7));
  ASSERT_TRUE(write_ply(path, c).ok());
  expect_cut_error(cut_between_open_and_read(path, 0.5), path);
  // In blocks (the out-of-core reader), cut after the second block: no block read after the
  // cut is handed on, those before the cut included (the file is no longer what it was).
  ASSERT_TRUE(write_ply(path, c).ok());
  std::size_t blocks = 0, points = 0;
  const Status s = read_ply_blocks(path, 20000, [&](PointCloud& b) {
    if (++blocks == 2) fs::resize_file(path, fs::file_size(path) / 2);
    points += b.size();
    return ok_status();
  });
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message().rfind(path + ": changed while it was read (", 0), 0u) << s.message();
  EXPECT_EQ(points, 40000u);
  fs::remove_all(dir);
}

TEST(FileCutWhileRead, AFileRewrittenInPlaceIsChangedNotRead) {
  // The same size, other bytes, a new modification time: no page is cut, the read is a mix.
  const std::string dir = test::scratch_dir("file_changed");
  const std::string path = copy_of(kLaz + "/PDAL/test/data/las/autzen_trim.las", dir);
  StatusOr<InputFile> file = InputFile::open(path);
  ASSERT_TRUE(file.ok()) << file.status().message();
  const fs::file_time_type before = fs::last_write_time(path);
  fs::copy_file(kLaz + "/PDAL/test/data/las/autzen_trim.las", path, fs::copy_options::overwrite_existing);
  fs::last_write_time(path, before + std::chrono::seconds(1));
  StatusOr<LoadedCloud> read = read_cloud(file.value());
  ASSERT_FALSE(read.ok());
  EXPECT_EQ(read.status().message().rfind(path + ": changed while it was read (", 0), 0u) << read.status().message();
  // Untouched, the same open file reads.
  StatusOr<InputFile> again = InputFile::open(path);
  ASSERT_TRUE(again.ok());
  EXPECT_TRUE(read_cloud(again.value()).ok());
  fs::remove_all(dir);
}

TEST(FileCutWhileReadDeathTest, ASigbusOutsideAGuardedMappingStillEndsTheProgram) {
  // The handler takes only its mappings' pages: any other SIGBUS is what it was.
  const std::string dir = test::scratch_dir("file_cut_other");
  const std::string path = dir + "/other.bin";
  {
    std::FILE* f = std::fopen(path.c_str(), "wb");
    ASSERT_TRUE(f);
    const std::string page(1 << 16, 'x');
    std::fwrite(page.data(), 1, page.size(), f);
    std::fclose(f);
  }
  StatusOr<MappedFile> guarded = MappedFile::open(path);  // the handler installed
  ASSERT_TRUE(guarded.ok());
  EXPECT_DEATH(
      {
        const int fd = ::open(path.c_str(), O_RDONLY);
        const auto* p = static_cast<const volatile char*>(::mmap(nullptr, 1 << 16, PROT_READ, MAP_PRIVATE, fd, 0));
        if (::truncate(path.c_str(), 0) != 0) std::_Exit(0);
        std::_Exit(p[40000] == 'x' ? 0 : 0);  // never reached: the read faults
      },
      "");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace px
