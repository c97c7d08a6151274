// LAZ out: LAS point records compressed as LASzip does, for writers of LAZ files (`convert`).
// The mirror of io/laz.h's decoder, sharing its models (io/laz_codec.h): what encode_laz
// writes, LazDecoder (and LASzip, laz-perf) read back to the same records, byte for byte.
//
// Point formats 0-3 with LASzip's point-wise chunked compression (compressor 2, items
// POINT10, GPSTIME11, RGB12 and BYTE of version 2) and 6-8 with its layered chunked
// compression (compressor 3, POINT14, RGB14, RGBNIR14 and BYTE14 of version 3, LASzip's and
// laz-perf's default, or 4). Fixed chunk sizes, or variable ones (COPC's nodes,
// encode_laz_variable); the waveform formats 4, 5, 9, 10 are refused.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "core/status.h"

namespace px {

struct LazOutput {
  std::vector<char> vlr;     // the LASzip VLR, its 54-byte VLR header included: add it to the file's VLRs
  std::vector<char> points;  // the point data: the chunk table's offset, the chunks, the chunk table
  std::vector<std::uint64_t> chunk_bytes;  // each chunk's compressed size, in order (the first at data_offset + 8)
};

// The bytes of the LASzip VLR encode_laz writes for this format and record length (its
// 54-byte VLR header included): what the point data moves by.
std::size_t laszip_vlr_bytes(int format, std::size_t record_length);

// Compresses records (count * record_length bytes of point format `format`, as a LAS file
// holds them) in chunks of chunk_size points. data_offset is where the point data will start
// in the written file (the chunk table's offset is absolute). The file that holds the result
// sets its point format's bit 7 (format | 0x80), counts one more VLR and starts its point
// data after it.
// item_version: 0 for the default (2 for formats 0-3, 3 for 6-8), or 4 for formats 6-8.
StatusOr<LazOutput> encode_laz(std::span<const char> records, int format, std::size_t record_length, std::uint64_t data_offset,
                               std::uint32_t chunk_size = 50000, int item_version = 0);

// The same in chunks of the given sizes (chunk_points: each chunk's points, at least 1, adding
// up to the records'; chunk i holds the records after chunk i - 1's): LASzip's variable chunk
// size (the VLR's chunk size 0xFFFFFFFF), its table listing each chunk's points with its
// bytes. What a COPC file's nodes are (io/copc_writer.h).
StatusOr<LazOutput> encode_laz_variable(std::span<const char> records, int format, std::size_t record_length,
                                        std::uint64_t data_offset, std::span<const std::uint64_t> chunk_points,
                                        int item_version = 0);

// For a writer that writes its chunks as they come (io/copc_writer.h CopcStreamWriter): the
// pieces of encode_laz_variable's output. The LASzip VLR of variable chunks (its 54-byte VLR
// header included); one chunk's bytes (records: its points, at least one; chunks are
// independent, so this runs on any thread); and the chunk table that follows the chunks
// (each chunk's points and bytes, in order).
StatusOr<std::vector<char>> laszip_vlr_variable(int format, std::size_t record_length, int item_version = 0);
StatusOr<std::vector<std::uint8_t>> encode_laz_chunk(std::span<const char> records, int format, std::size_t record_length,
                                                     int item_version = 0);
std::vector<char> laz_variable_chunk_table(std::span<const std::uint64_t> chunk_points, std::span<const std::uint64_t> chunk_bytes);

}  // namespace px
