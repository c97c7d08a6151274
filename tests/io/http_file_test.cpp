// HttpFile (io/http_file.h) against a real web server: Debian's lighttpd, started by each test on
// a loopback port with a document root of its own, its access log read back to count the bytes
// it served. The cases: range reads (only the ranges asked for travel, and their bytes are the
// file's), a 404, a server that ignores ranges, a file changed on the server, and a connection
// cut mid-transfer (asked again from where it stopped when the server comes back; an error
// when it does not).
#include "io/http_file.h"

#include "io/cloud_io.h"
#include "support/fixtures.h"
#include "support/lighttpd.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace px {
namespace {

namespace fs = std::filesystem;
using test::kLighttpd;
using test::Server;

std::vector<char> random_bytes(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<char> v(n);
  for (char& c : v) c = static_cast<char>(rng());
  return v;
}

void write_file(const fs::path& p, const std::vector<char>& bytes) {
  std::ofstream(p, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

class HttpFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(kLighttpd)) GTEST_FAIL() << kLighttpd << " is missing: run tools/install-deps.sh";
    dir_ = fs::temp_directory_path() / ("px_http_" + std::to_string(getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(HttpFileTest, OnlyTheRangesAskedForTravelAndTheyAreTheFilesBytes) {
  Server server(dir_);
  ASSERT_TRUE(server.running());
  const std::vector<char> data = random_bytes(8u << 20, 1);  // 8 MiB
  write_file(server.root() / "scan.bin", data);

  auto opened = HttpFile::open(server.url("scan.bin"));
  ASSERT_TRUE(opened.ok()) << opened.status().message();
  HttpFile& file = *opened.value();
  EXPECT_EQ(file.size(), data.size());
  EXPECT_TRUE(file.present({0, 64 * 1024}));
  EXPECT_FALSE(file.present({64 * 1024, 1}));

  // Three ranges far apart, two of them next to each other (one request), one inside what
  // the first request brought (none).
  const std::vector<ByteRange> ranges = {{3'000'000, 100'000}, {3'100'000, 50'000}, {6'000'000, 300'000}, {1000, 2000}};
  ASSERT_TRUE(file.fetch(ranges).ok());
  for (const ByteRange& r : ranges) {
    EXPECT_TRUE(file.present(r));
    EXPECT_TRUE(std::equal(data.begin() + r.offset, data.begin() + r.offset + r.bytes, file.bytes().begin() + r.offset))
        << "bytes at " << r.offset;
  }
  // The last bytes of the file too, then nothing new for a range fetched already.
  ASSERT_TRUE(file.fetch({data.size() - 10, 10}).ok());
  EXPECT_TRUE(std::equal(data.end() - 10, data.end(), file.bytes().end() - 10));
  const HttpStats before = file.stats();
  ASSERT_TRUE(file.fetch({3'050'000, 10'000}).ok());
  EXPECT_EQ(file.stats().requests, before.requests);

  const std::uint64_t asked = 64 * 1024 + 150'000 + 300'000 + 10;
  EXPECT_EQ(file.stats().requests, 4u);  // the head, 3,000,000-3,149,999, 6,000,000-..., the tail
  EXPECT_EQ(file.stats().bytes_received, asked);
  server.shut_down();
  EXPECT_EQ(server.bytes_served(), asked) << "what lighttpd logged as sent";
  EXPECT_LT(server.bytes_served(), data.size() / 10);

  // Past the end: an error, nothing asked.
  const auto past = file.fetch({data.size() - 5, 10});
  ASSERT_FALSE(past.ok());
  EXPECT_NE(past.message().find("past the file's end"), std::string::npos) << past.message();
}

TEST_F(HttpFileTest, ASmallFileComesWholeWithItsFirstRequest) {
  Server server(dir_);
  const std::vector<char> data = random_bytes(5000, 2);
  write_file(server.root() / "small.bin", data);
  auto opened = HttpFile::open(server.url("small.bin"));
  ASSERT_TRUE(opened.ok()) << opened.status().message();
  EXPECT_EQ(opened.value()->size(), 5000u);
  EXPECT_TRUE(opened.value()->present({0, 5000}));
  EXPECT_TRUE(std::equal(data.begin(), data.end(), opened.value()->bytes().begin()));
}

TEST_F(HttpFileTest, AMissingFileIsAnErrorNamingTheUrlAndTheStatus) {
  Server server(dir_);
  const auto opened = HttpFile::open(server.url("nothing.copc.laz"));
  ASSERT_FALSE(opened.ok());
  EXPECT_NE(opened.status().message().find(server.url("nothing.copc.laz")), std::string::npos) << opened.status().message();
  EXPECT_NE(opened.status().message().find("HTTP 404"), std::string::npos) << opened.status().message();
}

TEST_F(HttpFileTest, AServerThatIgnoresRangesIsRefused) {
  Server server(dir_, "server.range-requests = \"disable\"");
  write_file(server.root() / "scan.bin", random_bytes(4u << 20, 3));
  const auto opened = HttpFile::open(server.url("scan.bin"));
  ASSERT_FALSE(opened.ok());
  EXPECT_NE(opened.status().message().find("ignores range requests"), std::string::npos) << opened.status().message();
}

TEST_F(HttpFileTest, AFileChangedOnTheServerIsAnErrorNotOtherBytes) {
  Server server(dir_);
  write_file(server.root() / "scan.bin", random_bytes(2u << 20, 4));
  auto opened = HttpFile::open(server.url("scan.bin"));
  ASSERT_TRUE(opened.ok()) << opened.status().message();
  // A new file of the same size renamed into place: another inode and time, another ETag.
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  write_file(server.root() / "next.bin", random_bytes(2u << 20, 5));
  fs::rename(server.root() / "next.bin", server.root() / "scan.bin");
  const auto fetched = opened.value()->fetch({1'000'000, 1000});
  ASSERT_FALSE(fetched.ok());
  EXPECT_NE(fetched.message().find("changed on the server"), std::string::npos) << fetched.message();
  EXPECT_FALSE(opened.value()->present({1'000'000, 1000}));
}

TEST_F(HttpFileTest, ACutTransferIsAskedAgainFromWhereItStopped) {
  // 256 KiB a second: a 2 MiB range takes 8 s, so the server's kill lands mid-transfer.
  Server server(dir_, "connection.kbytes-per-second = 256");
  const std::vector<char> data = random_bytes(4u << 20, 6);
  write_file(server.root() / "scan.bin", data);
  auto opened = HttpFile::open(server.url("scan.bin"), 1024);
  ASSERT_TRUE(opened.ok()) << opened.status().message();
  std::thread cut([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    server.stop();  // the connection is cut...
    server.start();  // ...and the server back on the same port
  });
  const ByteRange range{1'000'000, 2u << 20};
  const Status fetched = opened.value()->fetch(range);
  cut.join();
  ASSERT_TRUE(fetched.ok()) << fetched.message();
  EXPECT_TRUE(std::equal(data.begin() + range.offset, data.begin() + range.offset + range.bytes,
                         opened.value()->bytes().begin() + range.offset));
  EXPECT_GE(opened.value()->stats().requests, 3u);  // the head, the cut transfer, the rest
  // What was asked again was only what the cut transfer lacked.
  EXPECT_EQ(opened.value()->stats().bytes_received, 1024 + range.bytes);
}

TEST_F(HttpFileTest, AConnectionCutForGoodIsAnErrorNotAHang) {
  Server server(dir_, "connection.kbytes-per-second = 256");
  write_file(server.root() / "scan.bin", random_bytes(4u << 20, 7));
  auto opened = HttpFile::open(server.url("scan.bin"), 1024);
  ASSERT_TRUE(opened.ok()) << opened.status().message();
  std::thread cut([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(1000));
    server.stop();  // and not started again
  });
  const Status fetched = opened.value()->fetch({1'000'000, 2u << 20});
  cut.join();
  ASSERT_FALSE(fetched.ok());
  EXPECT_NE(fetched.message().find("cut after"), std::string::npos) << fetched.message();
  EXPECT_NE(fetched.message().find("3 tries"), std::string::npos) << fetched.message();
  EXPECT_FALSE(opened.value()->present({1'000'000, 2u << 20}));
}

TEST_F(HttpFileTest, AScanReadOverHttpIsTheLocalFilesCloud) {
  Server server(dir_);
  const fs::path local = fs::path(PX_LAZ_DATA_DIR) / "PDAL/test/data/laz/las_with_several_extra_byte_bloc.laz";
  ASSERT_TRUE(fs::exists(local)) << local;
  fs::copy_file(local, server.root() / "survey.laz");
  const auto here = read_cloud(local.string());
  ASSERT_TRUE(here.ok()) << here.status().message();
  const auto there = read_cloud(server.url("survey.laz"));
  ASSERT_TRUE(there.ok()) << there.status().message();
  EXPECT_EQ(there.value().format, CloudFormat::Las);
  test::expect_same_cloud(here.value().cloud, there.value().cloud);
  EXPECT_EQ(there.value().cloud.intensity, here.value().cloud.intensity);
  server.shut_down();
  EXPECT_EQ(server.bytes_served(), fs::file_size(local));  // fetched once, whole
}

}  // namespace
}  // namespace px
