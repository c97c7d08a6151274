#include "io/http_file.h"

#include <curl/curl.h>
#include <sys/mman.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstring>
#include <map>
#include <mutex>
#include <thread>
#include <vector>

namespace px {
namespace {

constexpr int kMaxTransfers = 8;        // transfers at once
constexpr int kTries = 3;               // a cut transfer is asked again from where it stopped...
constexpr int kRetryDelayMs[kTries] = {0, 250, 1000};  // ...after these waits (a server restarting)
constexpr std::uint64_t kMergeGap = 16 * 1024;  // missing pieces this close are one request

void init_curl_once() {
  static std::once_flag once;
  std::call_once(once, [] { curl_global_init(CURL_GLOBAL_DEFAULT); });
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string trim(std::string s) {
  while (!s.empty() && (s.back() == '\r' || s.back() == '\n' || s.back() == ' ')) s.pop_back();
  std::size_t i = 0;
  while (i < s.size() && s[i] == ' ') ++i;
  return s.substr(i);
}

// One transfer: the bytes [offset, offset + bytes) into the file's mapping at the same place.
struct Transfer {
  CURL* curl = nullptr;
  char* dest = nullptr;         // the mapping's byte at offset
  std::uint64_t offset = 0, bytes = 0;
  std::uint64_t received = 0;   // body bytes written to dest
  std::uint64_t body_seen = 0;  // body bytes the server sent (more than asked: an error)
  long status = 0;              // the last status line's code (a redirect's come first)
  std::string content_range, etag, last_modified;
  char error[CURL_ERROR_SIZE] = {};
  // What the answer must say (empty: the first answer, which sets them).
  const std::string* expect_etag = nullptr;
  const std::string* expect_modified = nullptr;
  bool whole_file_ok = false;   // the first request: a 200 with the whole (small) file is an answer
};

std::size_t on_header(char* data, std::size_t size, std::size_t n, void* user) {
  auto& t = *static_cast<Transfer*>(user);
  const std::string line(data, size * n);
  if (line.rfind("HTTP/", 0) == 0) {  // a new answer (after a redirect): forget the last one's
    t.content_range.clear();
    t.etag.clear();
    t.last_modified.clear();
    const auto space = line.find(' ');
    t.status = space == std::string::npos ? 0 : std::strtol(line.c_str() + space + 1, nullptr, 10);
    return size * n;
  }
  const auto colon = line.find(':');
  if (colon == std::string::npos) return size * n;
  const std::string name = lower(line.substr(0, colon)), value = trim(line.substr(colon + 1));
  if (name == "content-range") t.content_range = value;
  if (name == "etag") t.etag = value;
  if (name == "last-modified") t.last_modified = value;
  return size * n;
}

std::size_t on_body(char* data, std::size_t size, std::size_t n, void* user) {
  auto& t = *static_cast<Transfer*>(user);
  const std::uint64_t count = size * n;
  if (t.status != 206 && !(t.status == 200 && t.whole_file_ok)) {  // an error page, or a 200 for a range: dropped
    t.body_seen += count;
    return t.status == 200 && t.body_seen > (1u << 20) ? 0 : count;  // (a whole file: cut after a MiB)
  }
  t.body_seen += count;
  if (t.received + count > t.bytes) return 0;  // more than asked for: cut (the check names it)
  std::memcpy(t.dest + t.received, data, count);
  t.received += count;
  return count;
}

// "bytes FIRST-LAST/TOTAL" (TOTAL may be "*"); false when it is not that.
bool parse_content_range(const std::string& value, std::uint64_t& first, std::uint64_t& last, std::uint64_t& total) {
  unsigned long long a = 0, b = 0, c = 0;
  char star = 0;
  if (std::sscanf(value.c_str(), "bytes %llu-%llu/%llu", &a, &b, &c) == 3) {
    first = a, last = b, total = c;
    return last >= first;
  }
  if (std::sscanf(value.c_str(), "bytes %llu-%llu/%c", &a, &b, &star) == 3 && star == '*') {
    first = a, last = b, total = 0;
    return last >= first;
  }
  return false;
}

void set_up(Transfer& t, const std::string& url) {
  curl_easy_setopt(t.curl, CURLOPT_URL, url.c_str());
  curl_easy_setopt(t.curl, CURLOPT_FOLLOWLOCATION, 1L);
  curl_easy_setopt(t.curl, CURLOPT_MAXREDIRS, 5L);
  curl_easy_setopt(t.curl, CURLOPT_CONNECTTIMEOUT, 10L);
  curl_easy_setopt(t.curl, CURLOPT_LOW_SPEED_LIMIT, 1L);  // under a byte a second...
  curl_easy_setopt(t.curl, CURLOPT_LOW_SPEED_TIME, 30L);  // ...for 30 s: cut
  curl_easy_setopt(t.curl, CURLOPT_NOSIGNAL, 1L);
  curl_easy_setopt(t.curl, CURLOPT_HEADERFUNCTION, on_header);
  curl_easy_setopt(t.curl, CURLOPT_HEADERDATA, &t);
  curl_easy_setopt(t.curl, CURLOPT_WRITEFUNCTION, on_body);
  curl_easy_setopt(t.curl, CURLOPT_WRITEDATA, &t);
  curl_easy_setopt(t.curl, CURLOPT_ERRORBUFFER, t.error);
  curl_easy_setopt(t.curl, CURLOPT_ACCEPT_ENCODING, "identity");  // byte offsets are the file's
  const std::string range = std::to_string(t.offset + t.received) + "-" + std::to_string(t.offset + t.bytes - 1);
  curl_easy_setopt(t.curl, CURLOPT_RANGE, range.c_str());  // libcurl copies it
}

// What a refusal means, for the one-line error.
std::string status_meaning(long status) {
  switch (status) {
    case 401: case 403: return " (the server refuses it)";
    case 404: case 410: return " (not on the server)";
    default: return status >= 500 ? " (the server failed)" : "";
  }
}

std::string range_text(std::uint64_t offset, std::uint64_t bytes) {
  return "bytes " + std::to_string(offset) + "-" + std::to_string(offset + bytes - 1);
}

}  // namespace

bool is_http_url(std::string_view path) { return path.rfind("http://", 0) == 0 || path.rfind("https://", 0) == 0; }

struct HttpFile::Impl {
  mutable std::mutex mutex;       // one fetch at a time; guards present and stats
  std::map<std::uint64_t, std::uint64_t> present;  // fetched ranges, begin -> end, disjoint, not touching
  std::string etag, last_modified;
  HttpStats stats;
  CURLM* multi = nullptr;
  std::vector<CURL*> handles;     // reused (connections stay open between fetches)

  ~Impl() {
    for (CURL* h : handles) curl_easy_cleanup(h);
    if (multi) curl_multi_cleanup(multi);
  }

  void mark(std::uint64_t begin, std::uint64_t end) {
    auto it = present.upper_bound(begin);
    if (it != present.begin() && std::prev(it)->second >= begin) {
      --it;
      begin = it->first;
      end = std::max(end, it->second);
      it = present.erase(it);
    }
    while (it != present.end() && it->first <= end) {
      end = std::max(end, it->second);
      it = present.erase(it);
    }
    present.emplace(begin, end);
  }

  // The parts of [begin, end) not present, in order.
  void missing(std::uint64_t begin, std::uint64_t end, std::vector<ByteRange>& out) const {
    auto it = present.upper_bound(begin);
    if (it != present.begin() && std::prev(it)->second > begin) --it;
    std::uint64_t at = begin;
    for (; it != present.end() && it->first < end; ++it) {
      if (it->first > at) out.push_back({at, it->first - at});
      at = std::max(at, it->second);
    }
    if (at < end) out.push_back({at, end - at});
  }
};

StatusOr<std::unique_ptr<HttpFile>> HttpFile::open(const std::string& url, std::uint64_t head) {
  init_curl_once();
  std::unique_ptr<HttpFile> file(new HttpFile);
  file->url_ = url;
  file->impl_ = std::make_unique<Impl>();
  Impl& impl = *file->impl_;
  impl.multi = curl_multi_init();
  for (int i = 0; i < kMaxTransfers; ++i) impl.handles.push_back(curl_easy_init());
  if (!impl.multi || std::find(impl.handles.begin(), impl.handles.end(), nullptr) != impl.handles.end())
    return Status::error(url + ": libcurl could not start");

  // The first request: its first head bytes into a buffer of their own (the file's size, and
  // so its mapping, is not known before the answer).
  head = std::max<std::uint64_t>(head, 1);
  std::vector<char> first(head);
  Transfer t;
  t.curl = impl.handles[0];
  t.dest = first.data();
  t.offset = 0;
  t.bytes = head;
  t.whole_file_ok = true;
  set_up(t, url);
  const CURLcode code = curl_easy_perform(t.curl);
  impl.stats.requests = 1;
  impl.stats.bytes_received = t.received;
  if (t.status == 200 && t.body_seen > head)
    return Status::error(url + ": the server ignores range requests (it answered 200 with more than the " +
                         std::to_string(head) + " bytes asked for)");
  if (code != CURLE_OK && code != CURLE_WRITE_ERROR)
    return Status::error(url + ": " + (t.error[0] ? std::string(t.error) : curl_easy_strerror(code)));
  if (t.status == 416) return Status::error(url + ": the file is empty (HTTP 416 for its first bytes)");
  if (t.status != 206 && t.status != 200)
    return Status::error(url + ": HTTP " + std::to_string(t.status) + status_meaning(t.status));
  std::uint64_t size = 0;
  if (t.status == 200) {
    size = t.received;  // the whole file, and it fit the first request
  } else {
    std::uint64_t a = 0, b = 0;
    if (!parse_content_range(t.content_range, a, b, size) || size == 0 || a != 0 || b + 1 != t.received)
      return Status::error(url + ": HTTP 206 without a usable Content-Range (\"" + t.content_range + "\") for " +
                           range_text(0, head));
  }
  if (code == CURLE_WRITE_ERROR)
    return Status::error(url + ": the server sent more than the " + range_text(0, head) + " asked for");
  impl.etag = t.etag;
  impl.last_modified = t.last_modified;

  file->size_ = size;
  file->mapped_ = static_cast<std::size_t>(size);
  void* base = mmap(nullptr, file->mapped_, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
  if (base == MAP_FAILED) {
    file->mapped_ = 0;
    return Status::error(url + ": cannot map " + std::to_string(size) + " bytes for the file (" + std::strerror(errno) + ")");
  }
  file->base_ = static_cast<char*>(base);
  std::memcpy(file->base_, first.data(), t.received);
  impl.mark(0, t.received);
  return file;
}

HttpFile::~HttpFile() {
  if (base_) munmap(base_, mapped_);
}

bool HttpFile::present(ByteRange range) const {
  std::lock_guard lock(impl_->mutex);
  std::vector<ByteRange> gaps;
  impl_->missing(range.offset, std::min(range.offset + range.bytes, size_), gaps);
  return gaps.empty() && range.offset + range.bytes <= size_;
}

HttpStats HttpFile::stats() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->stats;
}

Status HttpFile::fetch(std::span<const ByteRange> ranges) {
  std::lock_guard lock(impl_->mutex);
  Impl& impl = *impl_;
  // What is missing, merged where pieces lie within kMergeGap of each other.
  std::vector<ByteRange> sorted(ranges.begin(), ranges.end()), gaps, work;
  for (const ByteRange& r : sorted)
    if (r.offset > size_ || r.bytes > size_ - r.offset)
      return Status::error(url_ + ": " + range_text(r.offset, std::max<std::uint64_t>(r.bytes, 1)) + " lie past the file's end (" +
                           std::to_string(size_) + " bytes)");
  std::sort(sorted.begin(), sorted.end(), [](const ByteRange& a, const ByteRange& b) { return a.offset < b.offset; });
  for (const ByteRange& r : sorted)
    if (r.bytes) impl.missing(r.offset, r.offset + r.bytes, gaps);
  for (const ByteRange& g : gaps) {
    if (!work.empty() && g.offset <= work.back().offset + work.back().bytes + kMergeGap)
      work.back().bytes = std::max(work.back().offset + work.back().bytes, g.offset + g.bytes) - work.back().offset;
    else
      work.push_back(g);
  }
  if (work.empty()) return ok_status();

  // Up to kMaxTransfers at once; a transfer cut short is asked again for what it lacks.
  std::vector<Transfer> transfers(work.size());
  std::vector<int> tries(work.size(), 0);
  std::vector<std::size_t> queue;  // transfers waiting for a handle, in order
  for (std::size_t i = 0; i < work.size(); ++i) {
    transfers[i].offset = work[i].offset;
    transfers[i].bytes = work[i].bytes;
    transfers[i].dest = base_ + work[i].offset;
    transfers[i].expect_etag = &impl.etag;
    transfers[i].expect_modified = &impl.last_modified;
    queue.push_back(i);
  }
  std::reverse(queue.begin(), queue.end());
  std::vector<CURL*> idle(impl.handles.rbegin(), impl.handles.rend());
  std::map<CURL*, std::size_t> running;
  Status failure;
  auto start = [&](std::size_t i) {
    Transfer& t = transfers[i];
    t.curl = idle.back();
    idle.pop_back();
    t.status = 0;
    t.body_seen = 0;
    t.error[0] = 0;
    set_up(t, url_);
    ++tries[i];
    ++impl.stats.requests;
    curl_multi_add_handle(impl.multi, t.curl);
    running[t.curl] = i;
  };
  // The answer's checks: a 206 for exactly what was asked, of this file as it was opened.
  auto check = [&](const Transfer& t, std::uint64_t asked_from) -> Status {
    const std::string what = url_ + ": " + range_text(asked_from, t.offset + t.bytes - asked_from);
    if (t.status == 200) return Status::error(what + ": the server ignored the range (HTTP 200)");
    if (t.status == 412 || t.status == 416)
      return Status::error(what + ": HTTP " + std::to_string(t.status) + ": the file changed on the server since it was opened");
    if (t.status != 206) return Status::error(what + ": HTTP " + std::to_string(t.status) + status_meaning(t.status));
    std::uint64_t a = 0, b = 0, total = 0;
    if (!parse_content_range(t.content_range, a, b, total) || a != asked_from || b != t.offset + t.bytes - 1)
      return Status::error(what + ": the answer's Content-Range is \"" + t.content_range + "\"");
    if ((total && total != size_) || t.etag != *t.expect_etag || t.last_modified != *t.expect_modified)
      return Status::error(what + ": the file changed on the server since it was opened (" +
                           (total != size_ && total ? "size " + std::to_string(size_) + " now " + std::to_string(total)
                                                    : "ETag " + *t.expect_etag + " now " + t.etag) +
                           ")");
    return ok_status();
  };
  std::vector<std::uint64_t> asked_from(work.size());
  using Clock = std::chrono::steady_clock;
  std::vector<std::pair<Clock::time_point, std::size_t>> waiting;  // transfers to ask again, and when
  auto launch = [&] {
    const auto now = Clock::now();
    for (auto it = waiting.begin(); it != waiting.end();) {
      if (it->first <= now) {
        queue.push_back(it->second);
        it = waiting.erase(it);
      } else {
        ++it;
      }
    }
    while (!queue.empty() && !idle.empty() && failure.ok()) {
      const std::size_t i = queue.back();
      queue.pop_back();
      asked_from[i] = transfers[i].offset + transfers[i].received;
      start(i);
    }
  };
  launch();
  while (!running.empty() || (!waiting.empty() && failure.ok())) {
    int still = 0;
    curl_multi_perform(impl.multi, &still);
    int left = 0;
    while (CURLMsg* msg = curl_multi_info_read(impl.multi, &left)) {
      if (msg->msg != CURLMSG_DONE) continue;
      CURL* h = msg->easy_handle;
      const CURLcode code = msg->data.result;
      const std::size_t i = running.at(h);
      running.erase(h);
      curl_multi_remove_handle(impl.multi, h);
      idle.push_back(h);
      Transfer& t = transfers[i];
      if (!failure.ok()) continue;
      if (t.status != 0) {  // an answer came (whole, or cut in its body): what it says must hold
        if (Status s = check(t, asked_from[i]); !s.ok()) {
          failure = s;
          continue;
        }
      }
      if (code == CURLE_OK && t.received == t.bytes) {
        impl.mark(t.offset, t.offset + t.bytes);
        continue;
      }
      if (code == CURLE_WRITE_ERROR) {
        failure = Status::error(url_ + ": " + range_text(asked_from[i], t.offset + t.bytes - asked_from[i]) +
                                ": the server sent more than was asked for");
        continue;
      }
      if (tries[i] >= kTries) {  // cut (or refused) every time
        failure = Status::error(url_ + ": " + range_text(t.offset, t.bytes) + ": the transfer was cut after " +
                                std::to_string(t.received) + " of " + std::to_string(t.bytes) + " bytes, " +
                                std::to_string(kTries) + " tries (" +
                                (t.error[0] ? std::string(t.error) : std::string(curl_easy_strerror(code))) + ")");
        continue;
      }
      waiting.emplace_back(Clock::now() + std::chrono::milliseconds(kRetryDelayMs[tries[i]]), i);  // asked again from where it stopped
    }
    launch();
    if (!running.empty())
      curl_multi_poll(impl.multi, nullptr, 0, 100, nullptr);
    else if (!waiting.empty())
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  for (const Transfer& t : transfers) impl.stats.bytes_received += t.received;  // a re-fetch adds what it lacked
  return failure;
}

}  // namespace px
