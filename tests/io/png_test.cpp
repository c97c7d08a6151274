#include "io/png_io.h"

#include <sys/resource.h>

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "io/file_io.h"

namespace px {
namespace {

TEST(Png, WriteThenReadGivesTheSamePixels) {
  Image<Rgba8> img(37, 11);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) img.at(x, y) = pack_rgba(std::uint8_t(x * 7), std::uint8_t(y * 23), std::uint8_t(x ^ y));
  const std::string path = (std::filesystem::temp_directory_path() / "px_png_test.png").string();
  ASSERT_TRUE(write_png(path, img).ok());
  StatusOr<Image<Rgba8>> back = read_png(path);
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back.value().width, 37);
  EXPECT_EQ(back.value().data, img.data);
  std::filesystem::remove(path);
}

TEST(Png, AFailedWriteLeavesNothingBehind) {
  const auto dir = std::filesystem::temp_directory_path() / "px_png_test_dir";
  std::filesystem::remove_all(dir);
  Status s = write_png((dir / "x.png").string(), Image<Rgba8>(4, 4));
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("x.png: cannot write"), std::string::npos) << s.message();
  EXPECT_FALSE(std::filesystem::exists(dir));
  EXPECT_FALSE(read_png((dir / "missing.png").string()).ok());
}

std::vector<char> bytes_of_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}
std::vector<std::string> names_in(const std::filesystem::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir)) names.push_back(e.path().filename().string());
  return names;
}

// A fresh directory holding an older x.png (4 x 4, one colour).
std::filesystem::path dir_with_older_png(const char* name) {
  const auto dir = std::filesystem::temp_directory_path() / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  EXPECT_TRUE(write_png((dir / "x.png").string(), Image<Rgba8>(4, 4, pack_rgba(9, 8, 7))).ok());
  return dir;
}

TEST(Png, AWriteThatFailsMidwayKeepsTheOlderFileAndLeavesNoTemporary) {
  // The temporary file exists and is being written when the write fails: the file-size
  // limit (RLIMIT_FSIZE, SIGXFSZ ignored so write() returns EFBIG) stops a 300 x 300 noise
  // image (~270 kB) at 4 kB. The error names the file; the older x.png is untouched; no
  // temporary file is left.
  const auto dir = dir_with_older_png("px_png_fail_midway");
  const std::vector<char> older = bytes_of_file(dir / "x.png");
  ASSERT_FALSE(older.empty());
  Image<Rgba8> noise(300, 300);
  std::mt19937 rng(7);
  for (Rgba8& p : noise.data) p = pack_rgba(std::uint8_t(rng()), std::uint8_t(rng()), std::uint8_t(rng()));
  rlimit saved{};
  ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &saved), 0);
  rlimit small = saved;
  small.rlim_cur = 4096;
  auto* previous_handler = std::signal(SIGXFSZ, SIG_IGN);
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &small), 0);
  const Status s = write_png((dir / "x.png").string(), noise);
  setrlimit(RLIMIT_FSIZE, &saved);
  std::signal(SIGXFSZ, previous_handler);
  ASSERT_FALSE(s.ok());
  // libpng sees fwrite's short count first and fails the encoding (write_file_atomic's own
  // check, ferror, would say "write failed (disk full?)").
  EXPECT_EQ(s.message(), (dir / "x.png").string() + ": PNG encoding failed");
  EXPECT_EQ(bytes_of_file(dir / "x.png"), older);
  EXPECT_EQ(names_in(dir), std::vector<std::string>{"x.png"});
  // And without the limit the same write succeeds (the limit is what failed it).
  ASSERT_TRUE(write_png((dir / "x.png").string(), noise).ok());
  EXPECT_EQ(read_png((dir / "x.png").string()).value().data, noise.data);
  std::filesystem::remove_all(dir);
}

TEST(FileIo, ABodyThatFailsAfterTheTemporaryExistsKeepsTheOlderFile) {
  // write_file_atomic itself: the body sees its temporary file next to the target, writes
  // into it, then fails; the error is the body's, the temporary is removed, the older file
  // stays. A target that cannot be renamed over (a directory) fails the same way.
  const auto dir = dir_with_older_png("px_atomic_fail");
  const std::vector<char> older = bytes_of_file(dir / "x.png");
  bool saw_temporary = false;
  const Status s = write_file_atomic((dir / "x.png").string(), [&](std::FILE* f) {
    for (const std::string& n : names_in(dir)) saw_temporary |= n.rfind("x.png.tmp-", 0) == 0;
    std::fputs("partial", f);
    return Status::error("body failed");
  });
  EXPECT_TRUE(saw_temporary);
  EXPECT_EQ(s.message(), "body failed");
  EXPECT_EQ(bytes_of_file(dir / "x.png"), older);
  EXPECT_EQ(names_in(dir), std::vector<std::string>{"x.png"});
  std::filesystem::create_directories(dir / "sub.png");
  const Status r = write_png((dir / "sub.png").string(), Image<Rgba8>(4, 4));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("sub.png: cannot rename into place"), std::string::npos) << r.message();
  EXPECT_TRUE(std::filesystem::is_directory(dir / "sub.png"));
  EXPECT_TRUE(std::filesystem::is_empty(dir / "sub.png"));
  auto names = names_in(dir);
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"sub.png", "x.png"}));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace px
