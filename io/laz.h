// LAZ (LASzip-compressed LAS) point records, decoded without a library.
//
// A LAZ file is a LAS file whose point format has bit 7 set and whose point records are
// replaced by LASzip's compressed stream, described by the LASzip VLR (user id
// "laszip encoded", record id 22204). The stream is cut into chunks that decode
// independently, listed by a chunk table. LazDecoder turns one chunk back into the bytes an
// uncompressed LAS file holds for those points, record for record, so the LAS reader
// (io/las.cpp) converts both the same way.
//
// What it decodes: LASzip 2 and later, point formats 0-3 (compressor 2: point-wise chunks,
// items POINT10, GPSTIME11, RGB12 and BYTE of version 2) and 6-8 (compressor 3: layered
// chunks, POINT14, RGB14, RGBNIR14 and BYTE14 of version 3 or 4), extra bytes, fixed and
// variable chunk sizes (COPC), the chunk table's offset at the stream's start or in the
// file's last 8 bytes. Refused with a one-line error: LASzip 1.x (compressor 1, items v1),
// the waveform formats 4, 5, 9 and 10, an item list that is not the point format's, a file
// whose writer stopped before its chunk table. docs/io-lod.md ("LAZ") has the details.
//
// The bytes are untrusted: the VLR, the chunk table and every chunk are checked against the
// file and the header before anything is allocated; a decoder that runs off its chunk's
// bytes is an error, never a read outside the file. Errors name the file and the byte
// offset of what was wrong ("scan.laz: byte 18203: ..."), one line.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/status.h"

namespace px {

// What the LAS public header says, as io/las.cpp has read and checked it.
struct LasFacts {
  std::size_t header_size = 0;    // bytes of the public header (VLRs follow)
  std::uint32_t vlr_count = 0;    // VLRs after the header
  std::size_t data_offset = 0;    // the point data (here: the compressed stream) starts here
  std::uint64_t count = 0;        // points in the file
  int format = 0;                 // point data format, the compression bits (6 and 7) cleared
  std::size_t record_length = 0;  // bytes of one uncompressed record
};

// One compressed item of a record (LASzip's item list): POINT10, GPSTIME11, RGB12, BYTE, ...
struct LazItem {
  std::uint16_t type = 0, size = 0, version = 0;
};

// One chunk of the stream: where its bytes are and which points it holds.
struct LazChunk {
  std::uint64_t offset = 0;       // absolute file offset of the chunk's first byte
  std::uint64_t bytes = 0;        // compressed size
  std::uint64_t first_point = 0;  // index of its first point in the file
  std::uint64_t points = 0;       // points it holds
};

class LazDecoder {
 public:
  // Reads the LASzip VLR and the chunk table. file is the whole file (it must outlive the
  // decoder, which keeps the span); name is used in error messages. On success the chunks
  // lie inside the file, one after the other from data_offset + 8, and hold facts.count
  // points in all, at most 1 + 2048 a compressed byte each (what LASzip's models can code at
  // best, doubled): so the caller may allocate facts.count records. A file of 0 points has
  // no chunks (its table is not read).
  static StatusOr<LazDecoder> open(std::span<const char> file, const LasFacts& facts, const std::string& name);

  const std::vector<LazChunk>& chunks() const { return chunks_; }
  const std::vector<LazItem>& items() const { return items_; }
  int compressor() const { return compressor_; }            // 2: point-wise chunked (items v2), 3: layered (v3, v4)
  std::uint32_t chunk_size() const { return chunk_size_; }  // points a chunk; 0xFFFFFFFF: variable

  // Decodes chunk i (< chunks().size()) into out, which holds exactly chunks()[i].points *
  // record_length bytes: the records as an uncompressed LAS file holds them. Const and
  // thread-safe: chunks decode concurrently. Each call allocates its models (under a
  // megabyte, nothing per point); out is written whole on success, and may be partly
  // written when it fails.
  Status decode(std::size_t i, std::span<char> out) const { return decode(chunks_[i], out); }
  // The same for a chunk found elsewhere (a COPC hierarchy's node: offset, bytes, points),
  // checked against the file first (check).
  Status decode(const LazChunk& chunk, std::span<char> out) const;
  // Whether a chunk found elsewhere lies inside the file and its bytes can hold its points
  // (at most 1 + 2048 a byte, as open checks the table's): what decode checks before it
  // reads, for a caller that allocates its records first.
  Status check(const LazChunk& chunk) const;

 private:
  std::span<const char> file_;
  std::string name_;
  LasFacts facts_;
  int compressor_ = 0;
  std::uint32_t chunk_size_ = 0;
  std::vector<LazItem> items_;
  std::vector<LazChunk> chunks_;
  // The record's items as the chunk decoders take them (io/laz_internal.h's RecordLayout).
  bool gps_ = false, v4_ = false;
  int color_ = 0;          // 0: none, 1: RGB, 2: RGB and NIR
  std::size_t extra_ = 0;  // extra bytes
};

}  // namespace px
