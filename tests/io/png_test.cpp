#include "io/png_io.h"

#include <filesystem>

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace px
