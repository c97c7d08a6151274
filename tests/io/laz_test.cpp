// LazDecoder (io/laz.h) on LAZ files written by other tools (../shared/data/laz, its
// MANIFEST.tsv): every file with a bit-identical .las twin decodes to the twin's records byte
// for byte, and every file the laz-perf oracle read decodes to the records whose sha256 it
// recorded; then the container's and the chunks' errors, each one line naming the file and a
// byte offset, on files made bad in each way the issue lists.
#include "io/laz.h"

#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "io/laz_writer.h"
#include "support/las_facts.h"
#include "support/manifest.h"
#include "support/sha256.h"

namespace px {
namespace {

const std::string kData = PX_LAZ_DATA_DIR;

std::vector<char> read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// MANIFEST.tsv's rows as column -> value.
std::vector<std::map<std::string, std::string>> manifest() { return test::laz_manifest(kData); }

// Every chunk decoded in file order; the error of the first chunk that fails.
StatusOr<std::vector<char>> decode_all(const std::vector<char>& file, const std::string& name) {
  const auto facts = test::read_las_facts(file);
  if (!facts) return Status::error(name + ": not a LAS file");
  PX_ASSIGN_OR_RETURN(LazDecoder d, LazDecoder::open(file, *facts, name));
  std::vector<char> records(std::size_t(facts->count) * facts->record_length);
  for (std::size_t i = 0; i < d.chunks().size(); ++i) {
    const LazChunk& c = d.chunks()[i];
    std::span<char> out(records.data() + c.first_point * facts->record_length, std::size_t(c.points) * facts->record_length);
    PX_RETURN_IF_ERROR(d.decode(i, out));
  }
  return records;
}

std::string sha256(const std::vector<char>& b) {
  test::Sha256 s;
  s.add(b.data(), b.size());
  return s.hex();
}

void expect_one_line_error(const Status& s, const std::string& name, const std::string& what) {
  ASSERT_FALSE(s.ok());
  const std::string& m = s.message();
  EXPECT_EQ(m.rfind(name + ": byte ", 0), 0u) << m;
  EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  EXPECT_NE(m.find(what), std::string::npos) << m;
}

TEST(LazData, TheSharedDataIsThere) {
  ASSERT_FALSE(manifest().empty()) << kData << "/MANIFEST.tsv is missing: the LAZ tests read ../shared/data/laz";
}

TEST(LazRead, EveryFileWithABitIdenticalTwinDecodesToItsRecords) {
  int checked = 0;
  for (const auto& row : manifest()) {
    const std::string twins = row.at("bit_identical_las_twin");
    if (twins.empty()) continue;
    SCOPED_TRACE(row.at("path"));
    StatusOr<std::vector<char>> got = decode_all(read_file(kData + "/" + row.at("path")), row.at("path"));
    ASSERT_TRUE(got.ok()) << got.status().message();
    // The manifest names every twin in its source repositories; those in the folder are compared.
    int present = 0;
    std::stringstream ss(twins);
    for (std::string twin; std::getline(ss, twin, ',');) {
      SCOPED_TRACE(twin);
      const std::vector<char> las = read_file(kData + "/" + twin);
      if (las.empty()) continue;
      ++present;
      const auto f = test::read_las_facts(las);
      ASSERT_TRUE(f.has_value());
      const std::size_t bytes = std::size_t(f->count) * f->record_length;
      ASSERT_EQ(got.value().size(), bytes);
      ASSERT_LE(f->data_offset + bytes, las.size());
      EXPECT_EQ(std::memcmp(got.value().data(), las.data() + f->data_offset, bytes), 0);
    }
    EXPECT_GE(present, 1);
    ++checked;
  }
  EXPECT_EQ(checked, 17);  // the manifest's 17 LAZ files with a twin
}

TEST(LazRead, EveryFileTheOracleReadDecodesToItsSha256) {
  int checked = 0;
  for (const auto& row : manifest()) {
    const std::string want = row.at("oracle_sha256_points");
    if (want.size() != 64) continue;  // not compressed, or "laz-perf npm FAILS"
    SCOPED_TRACE(row.at("path"));
    StatusOr<std::vector<char>> got = decode_all(read_file(kData + "/" + row.at("path")), row.at("path"));
    ASSERT_TRUE(got.ok()) << got.status().message();
    EXPECT_EQ(sha256(got.value()), want);
    ++checked;
  }
  // Formats 0-3 (items v2), 7 and 8 (v3), COPC files of 1, 5 and 65 nodes, an empty file.
  EXPECT_EQ(checked, 27);
}

TEST(LazRead, TheFormat8SurveyHasItsChunksAndItems) {
  const std::string name = "PDAL/test/data/laz/las_with_several_extra_byte_bloc.laz";
  const std::vector<char> file = read_file(kData + "/" + name);
  const auto facts = test::read_las_facts(file);
  ASSERT_TRUE(facts.has_value());
  StatusOr<LazDecoder> d = LazDecoder::open(file, *facts, name);
  ASSERT_TRUE(d.ok()) << d.status().message();
  EXPECT_EQ(d.value().compressor(), 3);
  EXPECT_EQ(d.value().chunk_size(), 50000u);
  ASSERT_EQ(d.value().chunks().size(), 14u);
  EXPECT_EQ(d.value().chunks().back().first_point + d.value().chunks().back().points, 697721u);
  ASSERT_EQ(d.value().items().size(), 3u);
  EXPECT_EQ(d.value().items()[1].type, 12);  // RGBNIR14
  EXPECT_EQ(d.value().items()[2].size, 3);   // BYTE14: three extra bytes
}

TEST(LazRead, ACopcFilesChunksAreItsVariableNodes) {
  const std::string name = "PDAL/test/data/copc/1.2-with-color.copc.laz";
  const std::vector<char> file = read_file(kData + "/" + name);
  const auto facts = test::read_las_facts(file);
  StatusOr<LazDecoder> d = LazDecoder::open(file, *facts, name);
  ASSERT_TRUE(d.ok()) << d.status().message();
  EXPECT_EQ(d.value().chunk_size(), 0xFFFFFFFFu);
  ASSERT_EQ(d.value().chunks().size(), 65u);
  std::uint64_t total = 0;
  for (const LazChunk& c : d.value().chunks()) {
    EXPECT_EQ(c.first_point, total);
    total += c.points;
  }
  EXPECT_EQ(total, 1065u);
  // A node decodes the same when its chunk comes from elsewhere (the COPC hierarchy).
  const LazChunk node = d.value().chunks()[7];
  std::vector<char> a(std::size_t(node.points) * facts->record_length), b(a.size());
  ASSERT_TRUE(d.value().decode(7, a).ok());
  ASSERT_TRUE(d.value().decode(node, b).ok());
  EXPECT_EQ(a, b);
}

// autzen_trim.laz with its chunk table's offset moved to the file's last 8 bytes (-1 at the
// start of the point data), as a writer to a stream that cannot seek leaves it.
std::vector<char> with_table_offset_at_the_end(std::vector<char> file) {
  const auto f = test::read_las_facts(file);
  std::int64_t table;
  std::memcpy(&table, file.data() + f->data_offset, 8);
  const std::int64_t minus_one = -1;
  std::memcpy(file.data() + f->data_offset, &minus_one, 8);
  file.insert(file.end(), reinterpret_cast<const char*>(&table), reinterpret_cast<const char*>(&table) + 8);
  return file;
}

TEST(LazRead, AChunkTableOffsetAtTheFilesEndReadsTheSame) {
  const std::vector<char> file = read_file(kData + "/PDAL/test/data/laz/autzen_trim.laz");
  StatusOr<std::vector<char>> a = decode_all(file, "a.laz"), b = decode_all(with_table_offset_at_the_end(file), "b.laz");
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a.value(), b.value());
  EXPECT_EQ(sha256(b.value()), "f4eb6d80bf1fa507ffdcdaa73606d09041982659a50ee3895957e0b2b347f54b");
}

TEST(LazRead, LaszipOneIsAOneLineErrorNamingIt) {
  const std::string name = "simple-laszip-compressor-version-1.2r0.laz";
  StatusOr<std::vector<char>> r = decode_all(read_file(kData + "/PDAL/test/data/laz/" + name), name);
  expect_one_line_error(r.status(), name,
                        "LASzip 1.2 r0 point-wise compression (compressor 1, items v1, LASzip 1.x) is not supported");
}

TEST(LazRead, TheGarbageHeaderTileIsAOneLineError) {
  const std::string name = "2-2-2-2.laz";
  const std::vector<char> file = read_file(kData + "/PDAL/test/data/ept/lone-star-invalid-tile/ept-data/" + name);
  ASSERT_FALSE(file.empty());
  const auto facts = test::read_las_facts(file);
  ASSERT_TRUE(facts.has_value());  // "LASF" and 227 bytes: the rest is garbage
  StatusOr<LazDecoder> d = LazDecoder::open(file, *facts, name);
  expect_one_line_error(d.status(), name, "");
}

TEST(LazMalformed, AChunkTableOffsetOutsideTheFile) {
  std::vector<char> file = read_file(kData + "/PDAL/test/data/laz/simple.laz");
  const auto f = test::read_las_facts(file);
  const std::int64_t past = std::int64_t(file.size()) + 100;
  std::memcpy(file.data() + f->data_offset, &past, 8);
  const Status s = decode_all(file, "t.laz").status();
  expect_one_line_error(s, "t.laz", "lies outside the compressed points");
  EXPECT_EQ(s.message().rfind("t.laz: byte " + std::to_string(f->data_offset) + ": ", 0), 0u) << s.message();
  const std::int64_t inside_header = 12;
  std::memcpy(file.data() + f->data_offset, &inside_header, 8);
  expect_one_line_error(decode_all(file, "t.laz").status(), "t.laz", "lies outside");
}

TEST(LazMalformed, APointCountThatDisagreesWithTheChunkTable) {
  std::vector<char> file = read_file(kData + "/PDAL/test/data/laz/autzen_trim.laz");  // 110,000 points, chunks of 50,000
  const std::uint32_t more = 160000;                                                  // four chunks' worth, the table lists three
  std::memcpy(file.data() + 107, &more, 4);
  expect_one_line_error(decode_all(file, "t.laz").status(), "t.laz", "lists 3 chunks, but 160000 points");
  const std::uint32_t fewer = 40000;
  std::memcpy(file.data() + 107, &fewer, 4);
  expect_one_line_error(decode_all(file, "t.laz").status(), "t.laz", "lists 3 chunks, but 40000 points");
  // Variable chunks: the table's counts must add up to the header's.
  std::vector<char> copc = read_file(kData + "/PDAL/test/data/copc/1.2-with-color.copc.laz");
  const std::uint64_t one_more = 1066;
  const std::uint32_t legacy = 1066;
  std::memcpy(copc.data() + 247, &one_more, 8);
  std::memcpy(copc.data() + 107, &legacy, 4);
  expect_one_line_error(decode_all(copc, "c.laz").status(), "c.laz", "hold 1065 points, the header says 1066");
}

TEST(LazMalformed, MorePointsThanAChunksBytesCanCodeAreRefusedBeforeAllocating) {
  std::vector<char> file = read_file(kData + "/laz-perf/cpp/test/raw-sets/point10-1.0.laz");  // 1 point, its only VLR LASzip's
  const auto f = test::read_las_facts(file);
  const std::uint32_t billion = 1000000000;
  std::memcpy(file.data() + 107, &billion, 4);                       // the header's count
  std::memcpy(file.data() + f->header_size + 54 + 12, &billion, 4);  // the VLR's chunk size: one chunk
  expect_one_line_error(decode_all(file, "t.laz").status(), "t.laz", "claims 1000000000 points in");
}

TEST(LazMalformed, ATruncatedChunkIsAnErrorNotARead) {
  const std::vector<char> file = read_file(kData + "/PDAL/test/data/laz/autzen_trim.laz");
  const auto facts = test::read_las_facts(file);
  StatusOr<LazDecoder> d = LazDecoder::open(file, *facts, "t.laz");
  ASSERT_TRUE(d.ok());
  const LazChunk whole = d.value().chunks()[1];
  std::vector<char> out(std::size_t(whole.points) * facts->record_length);
  // The chunk's bytes cut short: the decoder is bounded by the chunk's size, not the file's.
  for (std::uint64_t keep :
       {std::uint64_t(0), std::uint64_t(10), std::uint64_t(34), std::uint64_t(40), whole.bytes / 2, whole.bytes - 40}) {
    SCOPED_TRACE(keep);
    LazChunk cut = whole;
    cut.bytes = keep;
    expect_one_line_error(d.value().decode(cut, out), "t.laz",
                          keep < 34 ? "cannot hold 50000 points" : "ends before its 50000 points");
  }
  // Shorter than the raw first record (34 bytes here), for a count the bytes could hold.
  LazChunk tiny = whole;
  tiny.bytes = 20;
  tiny.points = 3;
  std::vector<char> three(3 * facts->record_length);
  expect_one_line_error(d.value().decode(tiny, three), "t.laz", "shorter than its first 34-byte record");
  // A chunk said to run past the end of the file.
  LazChunk past = whole;
  past.bytes = file.size();
  expect_one_line_error(d.value().decode(past, out), "t.laz", "run past the end of the file");
  // An output of the wrong size.
  std::vector<char> small(10);
  expect_one_line_error(d.value().decode(whole, small), "t.laz", "the output holds 10 bytes");
}

TEST(LazMalformed, ALayerRunningOffItsBytesIsAnError) {
  const std::vector<char> file = read_file(kData + "/copc.js/src/test/data/ellipsoid-1.4.laz");
  const auto facts = test::read_las_facts(file);
  StatusOr<LazDecoder> d = LazDecoder::open(file, *facts, "e.laz");
  ASSERT_TRUE(d.ok());
  const LazChunk c = d.value().chunks()[0];
  std::vector<char> out(std::size_t(c.points) * facts->record_length);
  ASSERT_TRUE(d.value().decode(c, out).ok());
  // Shrink the XY layer's size in a copy: its decoder runs out; the others shift.
  std::vector<char> bad = file;
  const std::size_t sizes = c.offset + facts->record_length + 4;
  std::uint32_t xy;
  std::memcpy(&xy, bad.data() + sizes, 4);
  xy /= 2;
  std::memcpy(bad.data() + sizes, &xy, 4);
  StatusOr<LazDecoder> db = LazDecoder::open(bad, *facts, "e.laz");
  ASSERT_TRUE(db.ok());
  expect_one_line_error(db.value().decode(c, out), "e.laz", "ends before its 50000 points");
  // Layer sizes adding up to more than the chunk.
  xy = 0x7FFFFFFF;
  std::memcpy(bad.data() + sizes, &xy, 4);
  expect_one_line_error(db.value().decode(c, out), "e.laz", "layer sizes add up to");
}

TEST(LazMalformed, AChunkTableCutInsideItsEntries) {
  const std::vector<char> file = read_file(kData + "/PDAL/test/data/laz/autzen_trim.laz");
  std::int64_t table;
  std::memcpy(&table, file.data() + test::read_las_facts(file)->data_offset, 8);
  const std::vector<char> cut(file.begin(), file.begin() + table + 8 + 3);  // the coder needs 4 bytes to start
  expect_one_line_error(decode_all(cut, "t.laz").status(), "t.laz", "ends inside its entries");
}

// Every prefix of a valid file is an error (the chunk table is at the end, or its offset is),
// the rule tests/io/las_test.cpp's EveryPrefixOfAValidFileFailsCleanly keeps for LAS, or, when
// it keeps every byte the decoders read (bytes may follow the chunk table: COPC's EVLRs, or
// padding), the same records.
TEST(LazMalformed, EveryPrefixOfAValidFileFailsCleanly) {
  const std::vector<char> small = read_file(kData + "/laz-perf/cpp/test/raw-sets/point-time.las.laz");
  const std::vector<char> layered = read_file(kData + "/PDAL/test/data/tindex/autzen_clip_native.copc.laz");
  for (const std::vector<char>* full : {&small, &layered}) {
    for (const std::vector<char>& variant : {*full, with_table_offset_at_the_end(*full)}) {
      StatusOr<std::vector<char>> whole = decode_all(variant, "full.laz");
      ASSERT_TRUE(whole.ok()) << whole.status().message();
      std::int64_t table;
      std::memcpy(&table, full->data() + test::read_las_facts(*full)->data_offset, 8);
      for (std::size_t n = 0; n < variant.size(); ++n) {
        const std::vector<char> prefix(variant.begin(), variant.begin() + std::ptrdiff_t(n));  // exact size for ASan
        const auto facts = test::read_las_facts(prefix);
        if (!facts) continue;  // shorter than a header: the LAS reader's error
        StatusOr<std::vector<char>> r = decode_all(prefix, "prefix.laz");
        if (r.ok()) {
          ASSERT_GT(std::int64_t(n), table + 8) << n;  // only what follows the table may go
          ASSERT_EQ(r.value(), whole.value()) << n;
          continue;
        }
        const std::string& m = r.status().message();
        ASSERT_EQ(m.rfind("prefix.laz: byte ", 0), 0u) << n << ": " << m;
        ASSERT_EQ(m.find('\n'), std::string::npos) << m;
      }
    }
  }
}

TEST(LazWrite, EveryLasTwinRoundTripsThroughTheWriter) {
  int checked = 0;
  for (const auto& row : manifest()) {
    if (row.at("compressed") != "False" || row.at("pf").size() != 1 || row.at("pf")[0] > '3') continue;
    SCOPED_TRACE(row.at("path"));
    const std::vector<char> las = read_file(kData + "/" + row.at("path"));
    const auto f = test::read_las_facts(las);
    ASSERT_TRUE(f.has_value());
    const std::span<const char> records(las.data() + f->data_offset, std::size_t(f->count) * f->record_length);
    for (std::uint32_t chunk : {50000u, 1000u, 1u}) {
      SCOPED_TRACE(chunk);
      StatusOr<std::vector<char>> laz = test::las_to_laz(las, chunk);
      ASSERT_TRUE(laz.ok()) << laz.status().message();
      StatusOr<std::vector<char>> back = decode_all(laz.value(), "w.laz");
      ASSERT_TRUE(back.ok()) << back.status().message();
      ASSERT_EQ(back.value().size(), records.size());
      EXPECT_EQ(std::memcmp(back.value().data(), records.data(), records.size()), 0);
    }
    ++checked;
  }
  EXPECT_GE(checked, 10);  // formats 0-3, LAS 1.0-1.4, extra bytes, the 110,000-point autzen_trim
}

TEST(LazWrite, ItsChunksAreByteForByteThoseLaszipWrote) {
  // Each LAZ file with a .las twin, written by LASzip 2.0 to 3.4 (and laz-perf, liblas,
  // PDAL through LASzip): its twin through our writer, in the file's chunk size, gives the same
  // compressed chunks, byte for byte (the encoder makes LASzip's choices).
  int checked = 0;
  for (const auto& row : manifest()) {
    const std::string twins = row.at("bit_identical_las_twin");
    if (twins.empty()) continue;
    SCOPED_TRACE(row.at("path"));
    std::vector<char> las;
    std::stringstream ss(twins);
    for (std::string twin; las.empty() && std::getline(ss, twin, ',');) las = read_file(kData + "/" + twin);
    const std::vector<char> theirs = read_file(kData + "/" + row.at("path"));
    StatusOr<std::vector<char>> ours = test::las_to_laz(las, std::uint32_t(std::stoul(row.at("chunk_size"))));
    ASSERT_TRUE(ours.ok()) << ours.status().message();
    auto chunks = [](const std::vector<char>& file) {  // from the first chunk to the table
      const auto f = test::read_las_facts(file);
      std::int64_t table;
      std::memcpy(&table, file.data() + f->data_offset, 8);
      return std::vector<char>(file.begin() + std::ptrdiff_t(f->data_offset + 8), file.begin() + table);
    };
    EXPECT_EQ(chunks(ours.value()), chunks(theirs));
    ++checked;
  }
  EXPECT_EQ(checked, 17);
}

TEST(LazWrite, EveryLayeredFileRoundTripsAsItemsV3AndV4) {
  // The layered files in the data (formats 7 and 8, extra bytes, the COPC files: the two
  // tindex ones switch scanner channel, where v3 and v4 differ), decoded, written again
  // as items v3 and v4 in chunks of 50,000 and 1,000 points, and decoded again. Format 6:
  // the format-7 records with their colour cut out.
  int checked = 0;
  for (const auto& row : manifest()) {
    if (row.at("laz_compressor") != "3") continue;
    SCOPED_TRACE(row.at("path"));
    const std::vector<char> file = read_file(kData + "/" + row.at("path"));
    const auto f = test::read_las_facts(file);
    StatusOr<std::vector<char>> records = decode_all(file, row.at("path"));
    ASSERT_TRUE(records.ok()) << records.status().message();
    std::vector<std::pair<int, std::vector<char>>> sets = {{f->format, records.value()}};
    if (f->format == 7) {
      std::vector<char> six;
      for (std::size_t i = 0; i < f->count; ++i) {
        const char* r = records.value().data() + i * f->record_length;
        six.insert(six.end(), r, r + 30);
        six.insert(six.end(), r + 36, r + f->record_length);
      }
      sets.push_back({6, six});
    }
    for (const auto& [format, recs] : sets) {
      const std::size_t R = recs.size() / f->count;
      for (int version : {3, 4}) {
        for (std::uint32_t chunk : {50000u, 1000u}) {
          SCOPED_TRACE(std::to_string(format) + " v" + std::to_string(version) + " chunk " + std::to_string(chunk));
          StatusOr<std::vector<char>> laz = test::laz14_of_records(file, recs, format, R, chunk, version);
          ASSERT_TRUE(laz.ok()) << laz.status().message();
          StatusOr<std::vector<char>> back = decode_all(laz.value(), "w.laz");
          ASSERT_TRUE(back.ok()) << back.status().message();
          EXPECT_TRUE(back.value() == recs);
        }
      }
    }
    ++checked;
  }
  EXPECT_EQ(checked, 6);  // the format-8 survey, ellipsoid-1.4 and four COPC files
}

TEST(LazWrite, WhatItCannotWriteIsAnError) {
  std::vector<char> records(30 * 4);
  EXPECT_FALSE(encode_laz(records, 5, 30, 1000).ok());                                    // waveforms
  EXPECT_FALSE(encode_laz(records, 6, 30, 1000, 50000, 2).ok());                          // layered formats: items v3 or v4
  EXPECT_FALSE(encode_laz(records, 1, 27, 1000).ok());                                    // shorter than format 1's 28 bytes
  EXPECT_FALSE(encode_laz(records, 0, 20, 1000, 0).ok());                                 // chunks of no points
  EXPECT_FALSE(encode_laz(std::span<const char>(records.data(), 25), 0, 20, 1000).ok());  // not whole records
  EXPECT_TRUE(encode_laz({}, 0, 20, 1000).ok());                                          // no points: no chunks
}

}  // namespace
}  // namespace px
