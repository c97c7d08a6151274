// The LAS and LAZ writer (io/las_writer.h): every .las of ../shared/data/laz, and the layered
// LAZ files there (formats 7 and 8), read, written as LAS and as LAZ, and read again to the
// same cloud in every column Parallax keeps; the written integers and fields are the
// input's; the laz-perf oracle reads our LAZ files to our records; the format rule and the
// header's counts on hand-made clouds; the errors (a coordinate outside int32, an unwritable
// path), each one line with nothing written.
#include "io/las_writer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support/fixtures.h"
#include <unistd.h>

#include "io/las.h"
#include "support/las_facts.h"
#include "support/sha256.h"

namespace px {
namespace {

const std::string kData = PX_LAZ_DATA_DIR;

using test::read_bytes;
std::string temp_dir() { return test::scratch_dir("las_write"); }

// The laz-perf oracle's reading of the LAZ file laz (NODE_PATH: where its module is) is the
// point records of las, our uncompressed writing of the same cloud: their SHA-256 and count.
void expect_oracle_reads_records(const std::string& node_path, const std::string& laz, const std::vector<char>& las) {
  const auto f = test::read_las_facts(las);
  ASSERT_TRUE(f);
  test::Sha256 sha;
  sha.add(las.data() + f->data_offset, std::size_t(f->count) * f->record_length);
  const std::string got =
      test::command_output("NODE_PATH='" + node_path + "' node '" + std::string(PX_LAZ_ORACLE) + "' '" + laz + "' 2>&1");
  EXPECT_NE(got.find("\"sha256\":\"" + sha.hex() + "\""), std::string::npos) << got;
  EXPECT_NE(got.find("\"n\":" + std::to_string(f->count) + ","), std::string::npos) << got;
}

// The uncompressed .las files of the data, and the layered LAZ files (formats 7, 8) whose
// clouds need formats 6-7.
const char* const kLas[] = {"PDAL/test/data/apps/simple.las",        "PDAL/test/data/autzen/autzen-utm.las",
                            "PDAL/test/data/las/autzen_trim.las",    "PDAL/test/data/las/extrabytes.las",
                            "laz-perf/cpp/test/raw-sets/1815.las",   "laz-perf/cpp/test/raw-sets/point-color.las",
                            "laz-perf/cpp/test/raw-sets/point-time.las", "laz-perf/cpp/test/raw-sets/point10-1.0.las",
                            "laz-perf/cpp/test/raw-sets/point10-1.1.las", "laz-perf/cpp/test/raw-sets/point10.las"};
const char* const kLayered[] = {"PDAL/test/data/laz/las_with_several_extra_byte_bloc.laz", "copc.js/src/test/data/ellipsoid-1.4.laz",
                                "PDAL/test/data/copc/1.2-with-color.copc.laz", "PDAL/test/data/tindex/autzen_clip_native.copc.laz"};

StatusOr<PointCloud> reread(const std::vector<char>& bytes) { return parse_las(bytes, "written.las"); }

TEST(LasWrite, EveryLasFileRoundTripsAsLasAndLaz) {
  for (const char* path : kLas) {
    SCOPED_TRACE(path);
    const std::vector<char> in = read_bytes(kData + "/" + path);
    ASSERT_FALSE(in.empty()) << kData << ": the shared LAZ data is missing";
    StatusOr<PointCloud> cloud = parse_las(in, path);
    ASSERT_TRUE(cloud.ok()) << cloud.status().message();
    for (bool compress : {false, true}) {
      SCOPED_TRACE(compress ? "laz" : "las");
      LasWriteOptions o;
      o.compress = compress;
      o.chunk_size = 500;  // several chunks even in the small files
      LasWritePlan plan;
      StatusOr<std::vector<char>> out = encode_las(cloud.value(), o, "out", &plan);
      ASSERT_TRUE(out.ok()) << out.status().message();
      EXPECT_FALSE(plan.chose_quantization);
      // 1815.las's 10 um scale over a kilometre: the reader's float offsets hold 61 um at its far
      // end (x and y), and the writer says so; the cloud still comes back bit for bit.
      const std::size_t coarse = std::string(path).find("1815") != std::string::npos ? 2 : 0;
      ASSERT_EQ(plan.notes.size(), coarse) << (plan.notes.empty() ? "" : plan.notes[0]);
      for (const std::string& note : plan.notes) EXPECT_NE(note.find("coarser than the scale 1e-05"), std::string::npos) << note;
      StatusOr<PointCloud> back = reread(out.value());
      ASSERT_TRUE(back.ok()) << back.status().message();
      test::expect_same_lidar_cloud(cloud.value(), back.value());
      StatusOr<LasHeaderInfo> h = read_las_header(out.value(), "out");
      ASSERT_TRUE(h.ok()) << h.status().message();
      EXPECT_EQ(h.value().compressed, compress);
    }
  }
}

// The fields the cloud keeps, as a record holds them: X, Y, Z, intensity, return bits
// (legacy byte 14's low six), class and its flags (byte 15), scan angle (16), GPS time, RGB.
std::vector<char> kept_fields(const std::vector<char>& file, std::size_t i) {
  const auto f = test::read_las_facts(file);
  const char* r = file.data() + f->data_offset + i * f->record_length;
  std::vector<char> v(r + 12, r + 14);
  v.push_back(char(r[14] & 63));
  v.insert(v.end(), r + 15, r + 17);
  const std::size_t gps = (f->format == 1 || f->format == 3) ? 20 : 0, rgb = f->format == 2 ? 20 : f->format == 3 ? 28 : 0;
  if (gps) v.insert(v.end(), r + gps, r + gps + 8);
  if (rgb) v.insert(v.end(), r + rgb, r + rgb + 6);
  return v;
}

TEST(LasWrite, TheWrittenRecordsHoldTheInputsIntegersAndFields) {
  for (const char* path : kLas) {
    SCOPED_TRACE(path);
    const std::vector<char> in = read_bytes(kData + "/" + path);
    StatusOr<PointCloud> cloud = parse_las(in, path);
    ASSERT_TRUE(cloud.ok());
    LasWritePlan plan;
    StatusOr<std::vector<char>> out = encode_las(cloud.value(), {}, "out", &plan);
    ASSERT_TRUE(out.ok());
    const auto fi = test::read_las_facts(in), fo = test::read_las_facts(out.value());
    EXPECT_EQ(fo->format, fi->format);  // formats 0-3 stay what they were
    EXPECT_EQ(fo->record_length, std::size_t(fi->format == 0 ? 20 : fi->format == 1 ? 28 : fi->format == 2 ? 26 : 34));
    ASSERT_EQ(fo->count, fi->count);
    // The integers exactly, but where the reader's float offsets are coarser than the scale
    // (the notes name the axis): there within half the float step (61 um at 10 um: 3 steps).
    for (std::size_t i = 0; i < fi->count; ++i) {
      ASSERT_EQ(kept_fields(out.value(), i), kept_fields(in, i)) << "point " << i;
      for (std::size_t k = 0; k < 3; ++k) {
        std::int32_t a, b;
        std::memcpy(&a, out.value().data() + fo->data_offset + i * fo->record_length + 4 * k, 4);
        std::memcpy(&b, in.data() + fi->data_offset + i * fi->record_length + 4 * k, 4);
        bool coarse = false;
        for (const std::string& note : plan.notes) coarse |= note[0] == "xyz"[k];
        ASSERT_LE(std::abs(std::int64_t(a) - b), coarse ? 3 : 0) << "point " << i << " axis " << k;
      }
    }
    // The header: the same scale and offset; bounds and counts by return those of the records.
    StatusOr<LasHeaderInfo> hi = read_las_header(in, path), ho = read_las_header(out.value(), "out");
    EXPECT_EQ(ho.value().quantization, hi.value().quantization);
    std::array<std::uint64_t, 15> by_return{};
    for (std::uint8_t r : cloud.value().return_number)
      if (r >= 1) ++by_return[r - 1];
    EXPECT_EQ(ho.value().points_by_return, by_return);
    for (std::size_t k = 0; k < 3; ++k) {
      const std::vector<float>& axis = k == 0 ? cloud.value().x : k == 1 ? cloud.value().y : cloud.value().z;
      const auto [low, high] = std::minmax_element(axis.begin(), axis.end());
      EXPECT_NEAR(ho.value().min[k], cloud.value().origin[k] + *low, 1e-6 * std::abs(ho.value().min[k]) + 1e-3) << k;
      EXPECT_NEAR(ho.value().max[k], cloud.value().origin[k] + *high, 1e-6 * std::abs(ho.value().max[k]) + 1e-3) << k;
    }
  }
}

TEST(LasWrite, LayeredFilesComeBackAsFormatsSixAndSevenTheSame) {
  for (const char* path : kLayered) {
    SCOPED_TRACE(path);
    const std::vector<char> in = read_bytes(kData + "/" + path);
    StatusOr<PointCloud> cloud = parse_las(in, path);
    ASSERT_TRUE(cloud.ok()) << cloud.status().message();
    for (bool compress : {false, true}) {
      LasWriteOptions o;
      o.compress = compress;
      LasWritePlan plan;
      StatusOr<std::vector<char>> out = encode_las(cloud.value(), o, "out", &plan);
      ASSERT_TRUE(out.ok()) << out.status().message();
      EXPECT_EQ(plan.format, cloud.value().color16.empty() ? 6 : 7);  // their angles are 0.006-degree steps
      EXPECT_EQ(plan.version_minor, 4);
      StatusOr<PointCloud> back = reread(out.value());
      ASSERT_TRUE(back.ok()) << back.status().message();
      test::expect_same_lidar_cloud(cloud.value(), back.value());
    }
  }
}

// A cloud of n points near a georeferenced origin, with the columns asked for.
PointCloud hand_cloud(std::size_t n, bool gps, bool rgb) {
  PointCloud c;
  c.origin = {637000.25, 851000.5, 400.0};
  c.quantization = Quantization{{0.01, 0.01, 0.01}, {637000.0, 851000.0, 0.0}};
  c.up = Axis::Z;
  for (std::size_t i = 0; i < n; ++i) {
    c.push(float(i) * 0.25f, float(i % 7) * 1.5f, float(i % 3));  // the first point at the origin, as a reader has it
    c.intensity.push_back(float(i * 100));
    c.classification.push_back(std::uint8_t(i % 10));
    c.class_flags.push_back(std::uint8_t(i % 8));
    c.return_number.push_back(std::uint8_t(1 + i % 3));
    c.return_count.push_back(3);
    c.scan_angle.push_back(float(int(i % 40) - 20));
    if (gps) c.gps_time.push_back(1e8 + double(i) * 1e-5);
    if (rgb) {
      c.color16.push_back({std::uint16_t(i * 300), std::uint16_t(i * 7), std::uint16_t(65535 - i)});
      c.color.push_back(pack_rgba(std::uint8_t((i * 300) >> 8), std::uint8_t((i * 7) >> 8), std::uint8_t((65535 - i) >> 8)));
      c.has_file_color = true;
    }
  }
  return c;
}

TEST(LasWrite, TheFormatIsTheSmallestThatHoldsTheCloud) {
  struct Case {
    bool gps, rgb;
    int legacy, layered;
  };
  for (const Case k : {Case{false, false, 0, 6}, Case{true, false, 1, 6}, Case{false, true, 2, 7}, Case{true, true, 3, 7}}) {
    SCOPED_TRACE(std::to_string(k.legacy));
    PointCloud c = hand_cloud(100, k.gps, k.rgb);
    LasWritePlan plan;
    StatusOr<std::vector<char>> out = encode_las(c, {}, "out", &plan);
    ASSERT_TRUE(out.ok()) << out.status().message();
    EXPECT_EQ(plan.format, k.legacy);
    EXPECT_EQ(plan.version_minor, 2);
    EXPECT_EQ(std::uint8_t(out.value()[104]), k.legacy);
    EXPECT_EQ(out.value()[25], 2);
    StatusOr<PointCloud> back = reread(out.value());
    ASSERT_TRUE(back.ok());
    test::expect_same_lidar_cloud(c, back.value());
    // Each value only formats 6-10 hold moves the cloud to them, and still round-trips.
    for (int need = 0; need < 5; ++need) {
      SCOPED_TRACE(need);
      PointCloud d = c;
      if (need == 0) d.classification[50] = 40;
      if (need == 1) d.return_number[3] = 9, d.return_count[3] = 12;
      if (need == 2) d.class_flags[7] = kOverlap;
      if (need == 3) d.scan_angle[9] = float(std::int16_t(250)) * 0.006f;  // 1.5 degrees
      if (need == 4) d.scan_angle[9] = 150;  // whole, but not an int8
      LasWritePlan p;
      StatusOr<std::vector<char>> o = encode_las(d, {}, "out", &p);
      ASSERT_TRUE(o.ok());
      EXPECT_EQ(p.format, k.layered);
      EXPECT_EQ(p.version_minor, 4);
      StatusOr<PointCloud> b = reread(o.value());
      ASSERT_TRUE(b.ok()) << b.status().message();
      if (d.gps_time.empty()) d.gps_time.assign(d.size(), 0.0);  // formats 6 and 7 always have GPS time
      // Whole-degree angles become 0.006-degree steps: exactly where the reader's int16 * 0.006f
      // gives them back (multiples of 3 degrees do); the others are rounded, and said.
      bool exact = true;
      for (float& a : d.scan_angle) {
        const float stepped = float(std::int16_t(std::nearbyint(a / 0.006f))) * 0.006f;
        if (stepped != a) a = stepped, exact = false;
      }
      EXPECT_EQ(p.notes.size(), exact ? 0u : 1u);
      test::expect_same_lidar_cloud(d, b.value());
    }
  }
}

TEST(LasWrite, TheHeaderCountsReturnsAndBoundsTheIntegers) {
  PointCloud c = hand_cloud(10, true, false);
  c.return_number = {1, 1, 2, 3, 1, 0, 5, 2, 1, 4};
  StatusOr<std::vector<char>> out = encode_las(c, {}, "out");
  ASSERT_TRUE(out.ok());
  StatusOr<LasHeaderInfo> h = read_las_header(out.value(), "out");
  ASSERT_TRUE(h.ok());
  EXPECT_EQ(h.value().count, 10u);
  const std::array<std::uint64_t, 15> want{4, 2, 1, 1, 1};  // return 0 counts nowhere
  EXPECT_EQ(h.value().points_by_return, want);
  // x: 0 .. 2.25 m from 637000.25; y: 0 .. 9 (i % 7 * 1.5 for i < 10); z: 0 .. 2 from 400.
  EXPECT_DOUBLE_EQ(h.value().min[0], 637000.25);
  EXPECT_DOUBLE_EQ(h.value().max[0], 637002.5);
  EXPECT_DOUBLE_EQ(h.value().min[1], 851000.5);
  EXPECT_DOUBLE_EQ(h.value().max[1], 851009.5);
  EXPECT_DOUBLE_EQ(h.value().min[2], 400.0);
  EXPECT_DOUBLE_EQ(h.value().max[2], 402.0);
}

TEST(LasWrite, ACloudWithoutAScaleGetsOneThatHoldsIt) {
  PointCloud c;  // as a PLY reader gives it: no quantization, no LiDAR columns, 8-bit colour
  c.origin = {2230000.125, 1370000.5, 12.0};
  for (int i = 0; i < 1000; ++i) {
    c.push(float(i) * 0.0371f, float(i % 13) * 0.73f, float(i % 5) * 0.011f);
    c.color.push_back(pack_rgba(std::uint8_t(i), std::uint8_t(255 - i % 256), 7));
  }
  c.has_file_color = true;
  LasWritePlan plan;
  StatusOr<std::vector<char>> out = encode_las(c, {}, "out", &plan);
  ASSERT_TRUE(out.ok()) << out.status().message();
  EXPECT_TRUE(plan.chose_quantization);
  EXPECT_EQ(plan.format, 2);
  // The largest offset is 37.06 m: float's step there is 2^-18 m, 3.8 um; the scale 1 um.
  EXPECT_DOUBLE_EQ(plan.resolution, std::ldexp(1.0, -18));
  EXPECT_DOUBLE_EQ(plan.quantization.scale[0], 1e-6);
  EXPECT_EQ(plan.quantization.offset, c.origin);
  StatusOr<PointCloud> back = reread(out.value());
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back.value().origin, c.origin);
  EXPECT_EQ(back.value().color, c.color);  // 8 bits as v * 257
  for (std::size_t i = 0; i < c.size(); ++i) {
    // half the scale, and the reader's float rounding (half a step of 3.8 um at most)
    ASSERT_NEAR(back.value().x[i], c.x[i], 0.5e-6 + 1.91e-6) << i;
    ASSERT_NEAR(back.value().y[i], c.y[i], 0.5e-6 + 1.91e-6) << i;
    ASSERT_NEAR(back.value().z[i], c.z[i], 0.5e-6 + 1.91e-6) << i;
  }
}

TEST(LasWrite, IntensityThatIsNotSixteenBitsIsMappedAndSaid) {
  PointCloud c = hand_cloud(5, false, false);
  c.intensity = {0.0f, 0.25f, 0.5f, 0.75f, 1.0f};
  LasWritePlan plan;
  StatusOr<std::vector<char>> out = encode_las(c, {}, "out", &plan);
  ASSERT_TRUE(out.ok());
  ASSERT_EQ(plan.notes.size(), 1u);
  EXPECT_NE(plan.notes[0].find("intensity 0..1 is not 16-bit integers"), std::string::npos) << plan.notes[0];
  StatusOr<PointCloud> back = reread(out.value());
  const std::vector<float> want{0, 16384, 32768, 49151, 65535};  // round(v * 65535)
  EXPECT_EQ(back.value().intensity, want);
}

void expect_one_line(const Status& s, const std::string& start, const std::string& what) {
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message().rfind(start, 0), 0u) << s.message();
  EXPECT_EQ(s.message().find('\n'), std::string::npos) << s.message();
  EXPECT_NE(s.message().find(what), std::string::npos) << s.message();
}

TEST(LasWrite, ACoordinateOutsideInt32IsAnErrorAndNothingIsWritten) {
  const std::string dir = temp_dir(), path = dir + "/far.las";
  PointCloud c = hand_cloud(20, false, false);
  c.quantization->scale = {0.001, 0.001, 0.001};
  c.y[13] = 2.2e6f;  // 2.2e9 mm from the offset
  for (bool compress : {false, true}) {
    LasWriteOptions o;
    o.compress = compress;
    expect_one_line(write_las(path, c, o), path + ": point 13's y 3051000.5 does not fit LAS's 32-bit integers at scale 0.001",
                    "offset 851000");
    EXPECT_FALSE(std::filesystem::exists(path));
    EXPECT_TRUE(std::filesystem::is_empty(dir));  // no temporary file either
  }
  std::filesystem::remove_all(dir);
}

TEST(LasWrite, AnUnwritablePathIsAnErrorNamingIt) {
  const PointCloud c = hand_cloud(3, false, false);
  const std::string path = "/nonexistent-dir/out.laz";
  LasWriteOptions o;
  o.compress = true;
  expect_one_line(write_las(path, c, o), path + ": cannot write", "No such file");
  expect_one_line(write_las("/tmp/x.las", PointCloud{}, {}), "/tmp/x.las: the cloud has no points", "zero points");
}

TEST(LasWrite, TheCrsVlrsAndTheGpsTimeKindAreKept) {
  const std::string path = kData + "/PDAL/test/data/las/autzen_trim.las";  // GeoTIFF keys
  const std::vector<char> in = read_bytes(path);
  StatusOr<LasHeaderInfo> hi = read_las_header(in, path);
  ASSERT_TRUE(hi.ok());
  ASSERT_NE(hi.value().crs, "");
  const LasKept kept = las_kept_vlrs(in, hi.value());
  EXPECT_GE(kept.vlrs.size(), 1u);
  LasWriteOptions o;
  o.vlrs = kept.vlrs;
  o.global_encoding = 1;
  o.compress = true;
  StatusOr<std::vector<char>> out = encode_las(parse_las(in, path).value(), o, "out");
  ASSERT_TRUE(out.ok());
  StatusOr<LasHeaderInfo> ho = read_las_header(out.value(), "out");
  ASSERT_TRUE(ho.ok()) << ho.status().message();
  EXPECT_EQ(ho.value().crs, hi.value().crs);
  EXPECT_EQ(ho.value().vlrs.size(), kept.vlrs.size() + 1);  // and LASzip's
  EXPECT_EQ(out.value()[6], 1);
}

// A second reader, npm laz-perf (tests/io/laz_perf_read.cjs, as ../shared/checks/laz_oracle.cjs
// reads the data's files), reads each LAZ file we write to the records of the same cloud
// written uncompressed. It needs node and laz-perf@0.0.7, which
// tools/fetch-data.sh installs into .cache/npm (NODE_PATH, if set, is used instead); without
// them the test fails, naming that script.
TEST(LasWrite, TheOracleReadsOurLazToOurRecords) {
  const std::string node_path = std::getenv("NODE_PATH") ? std::getenv("NODE_PATH") : PX_LAZ_PERF_MODULES;
  ASSERT_EQ(std::system("node --version >/dev/null 2>&1"), 0) << "node is missing: tools/install-deps.sh installs it (with npm)";
  ASSERT_TRUE(std::filesystem::exists(node_path + "/laz-perf"))
      << node_path << "/laz-perf is missing: run tools/fetch-data.sh (it installs npm laz-perf@0.0.7 there, test-only)";
  const std::string dir = temp_dir();
  std::vector<std::pair<PointCloud, std::string>> clouds;
  for (const char* path : {"laz-perf/cpp/test/raw-sets/point10.las", "laz-perf/cpp/test/raw-sets/point-time.las",
                           "laz-perf/cpp/test/raw-sets/point-color.las", "PDAL/test/data/las/autzen_trim.las",
                           "copc.js/src/test/data/ellipsoid-1.4.laz", "PDAL/test/data/laz/las_with_several_extra_byte_bloc.laz"})
    clouds.emplace_back(parse_las(read_bytes(kData + "/" + path), path).value(), path);
  PointCloud six = clouds.back().first;  // format 6: the survey without its colour
  six.color16.clear(), six.color.clear(), six.has_file_color = false;
  clouds.emplace_back(std::move(six), "the survey as format 6");
  std::vector<int> formats;
  for (std::size_t i = 0; i < clouds.size(); ++i) {
    SCOPED_TRACE(clouds[i].second);
    LasWritePlan plan;
    const StatusOr<std::vector<char>> las = encode_las(clouds[i].first, {}, "las", &plan);
    ASSERT_TRUE(las.ok());
    formats.push_back(plan.format);
    LasWriteOptions o;
    o.compress = true;
    o.chunk_size = 20000;
    const std::string laz = dir + "/" + std::to_string(i) + ".laz";
    ASSERT_TRUE(write_las(laz, clouds[i].first, o).ok());
    expect_oracle_reads_records(node_path, laz, las.value());
  }
  EXPECT_EQ(formats, (std::vector<int>{0, 1, 2, 3, 7, 7, 6}));
  std::filesystem::remove_all(dir);
}

// NIR (formats 8 and 10; io/las.h keeps it in PointCloud::nir): written as format 8 when asked
// (LasWriteOptions::nir: convert and write_cloud ask), LAS and LAZ (RGBNIR14), read back the
// same; not asked (the COPC writer), format 7 as before; laz-perf reads our format-8 LAZ to
// our records.
TEST(LasWrite, NirOfFormatEightRoundTripsAsFormatEight) {
  const std::string path = "PDAL/test/data/laz/las_with_several_extra_byte_bloc.laz";
  const StatusOr<PointCloud> cloud = parse_las(read_bytes(kData + "/" + path), path);
  ASSERT_TRUE(cloud.ok()) << cloud.status().message();
  const PointCloud& c = cloud.value();
  ASSERT_EQ(c.nir.size(), c.size()) << "format 8: NIR read";
  EXPECT_NE(std::count(c.nir.begin(), c.nir.end(), c.nir.front()), std::ptrdiff_t(c.size())) << "NIR varies";
  for (bool compress : {false, true}) {
    SCOPED_TRACE(compress ? "LAZ" : "LAS");
    LasWriteOptions o;
    o.compress = compress;
    o.nir = true;
    LasWritePlan plan;
    StatusOr<std::vector<char>> out = encode_las(c, o, "out", &plan);
    ASSERT_TRUE(out.ok()) << out.status().message();
    EXPECT_EQ(plan.format, 8);
    EXPECT_EQ(plan.record_length, 38u);
    StatusOr<PointCloud> back = reread(out.value());
    ASSERT_TRUE(back.ok()) << back.status().message();
    EXPECT_EQ(back.value().nir, c.nir);
    test::expect_same_lidar_cloud(c, back.value());
    o.nir = false;
    ASSERT_TRUE(encode_las(c, o, "out", &plan).ok());
    EXPECT_EQ(plan.format, 7) << "not asked: no NIR";
  }
  // The oracle reads our format-8 LAZ to our format-8 records.
  const std::string node_path = std::getenv("NODE_PATH") ? std::getenv("NODE_PATH") : PX_LAZ_PERF_MODULES;
  ASSERT_TRUE(std::filesystem::exists(node_path + "/laz-perf")) << node_path << "/laz-perf is missing: run tools/fetch-data.sh";
  LasWriteOptions o;
  o.nir = true;
  const StatusOr<std::vector<char>> las = encode_las(c, o, "las");
  ASSERT_TRUE(las.ok());
  const std::string dir = temp_dir();
  const std::string laz = dir + "/nir.laz";
  o.compress = true;
  o.chunk_size = 20000;
  ASSERT_TRUE(write_las(laz, c, o).ok());
  expect_oracle_reads_records(node_path, laz, las.value());
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace px
