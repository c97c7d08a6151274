// A file on a web server, read by HTTP range requests (libcurl): only the byte ranges a reader
// asks for travel.
//
// COPC is laid out to be read this way: the header, the hierarchy's pages and the nodes that
// the display shows are a small part of a large file. HttpFile gives a reader the file's whole
// address range as one span, of which only the ranges fetched so far hold the file's bytes
// (an anonymous mapping the size of the file, never reserved: the pages not fetched cost
// nothing and read as zeros), so a reader written for a file in memory reads a remote one
// unchanged once it has asked for the ranges it will touch. Fetched ranges stay for the
// object's life: the cache of nodes a window needs again as the pose changes.
//
// What the server must do, and what is an error (one line, naming the URL): answer range
// requests with 206 and a Content-Range (a server that answers 200 with the whole file is
// refused, unless the whole file fits the first request); not change the file while it is
// read (every answer's size and ETag, or Last-Modified, must be the first one's); not cut the
// connection for good (a transfer cut short is asked again from where it stopped, twice, then
// it is an error). Nothing waits for ever: connecting gives up after 10 s, and a transfer that
// receives nothing for 30 s is cut.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "core/status.h"

namespace px {

struct ByteRange {
  std::uint64_t offset = 0;
  std::uint64_t bytes = 0;
};

// What travelled: requests made and body bytes received (every try's, so a re-fetch counts).
struct HttpStats {
  std::uint64_t requests = 0;
  std::uint64_t bytes_received = 0;
};

// True for what HttpFile::open takes: a path that starts with http:// or https://.
bool is_http_url(std::string_view path);

class HttpFile {
 public:
  // Opens url with one range request for its first head bytes (a LAS header and its VLRs,
  // COPC's info VLR among them, fit the default), which also tells the file's size and the
  // validator later answers must match.
  static StatusOr<std::unique_ptr<HttpFile>> open(const std::string& url, std::uint64_t head = 64 * 1024);
  ~HttpFile();
  HttpFile(const HttpFile&) = delete;
  HttpFile& operator=(const HttpFile&) = delete;

  const std::string& url() const { return url_; }
  std::uint64_t size() const { return size_; }
  // The file's address range [0, size()); only fetched ranges hold the file's bytes.
  std::span<const char> bytes() const { return {base_, static_cast<std::size_t>(size_)}; }

  // Makes every range's bytes present in bytes() (ranges are clipped to the file; a range
  // past its end is an error). What is present already is not asked again; what is missing
  // is merged where pieces lie close and fetched by several transfers at once. Thread-safe:
  // concurrent calls are served one after the other.
  Status fetch(std::span<const ByteRange> ranges);
  Status fetch(ByteRange range) { return fetch(std::span<const ByteRange>(&range, 1)); }
  // True when every byte of range is present.
  bool present(ByteRange range) const;

  HttpStats stats() const;

  struct Impl;

 private:
  HttpFile() = default;
  std::string url_;
  std::uint64_t size_ = 0;
  char* base_ = nullptr;
  std::size_t mapped_ = 0;
  std::unique_ptr<Impl> impl_;
};

}  // namespace px
