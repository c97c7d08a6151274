// laz_records FILE [--threads N] [--repeat R] [--out RECORDS] [--hash no]: decodes a LAZ
// file's chunks with io/laz.h's LazDecoder as the LAS reader does (chunks over N threads, each
// with one scratch chunk of records) and prints the format, record length, point and chunk
// counts, the sha256 of the records in file order, the median wall time of R runs in points/s
// and the median CPU time of all threads (points per CPU second: what the cores gave on a
// machine others load). --out writes the records; --hash no skips the sha256 (to time the
// decoder alone). A test tool (docs/io-lod.md's speed); exits 1 with the decoder's one-line error.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>
#include <vector>

#include "io/laz.h"
#include "support/las_facts.h"
#include "support/sha256.h"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: laz_records FILE [--threads N] [--repeat R] [--out RECORDS]\n");
    return 2;
  }
  const std::string path = argv[1];
  int threads = 1, repeat = 1;
  std::string out_path;
  bool hash = true;
  for (int i = 2; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--threads")) threads = std::max(1, std::atoi(argv[i + 1]));
    else if (!std::strcmp(argv[i], "--repeat")) repeat = std::max(1, std::atoi(argv[i + 1]));
    else if (!std::strcmp(argv[i], "--out")) out_path = argv[i + 1];
    else if (!std::strcmp(argv[i], "--hash")) hash = std::strcmp(argv[i + 1], "no") != 0;
  }
  std::ifstream in(path, std::ios::binary);
  const std::vector<char> file((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto facts = px::test::read_las_facts(file);
  if (!facts) {
    std::fprintf(stderr, "%s: not a LAS file\n", path.c_str());
    return 1;
  }
  px::StatusOr<px::LazDecoder> dec = px::LazDecoder::open(file, *facts, path);
  if (!dec.ok()) {
    std::fprintf(stderr, "%s\n", dec.status().message().c_str());
    return 1;
  }
  const auto& chunks = dec.value().chunks();
  const std::size_t R = facts->record_length;
  std::vector<char> records(std::size_t(facts->count) * R);
  std::vector<double> walls, cpus;  // per run: wall seconds; CPU seconds of all threads (a loaded machine's honest share)
  auto cpu_now = [] {
    timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
  };
  std::string error;
  for (int run = 0; run < repeat; ++run) {
    // Each thread takes the next chunk, decodes it into its scratch buffer and copies it out.
    std::atomic<std::size_t> next{0};
    std::atomic<bool> failed{false};
    std::vector<std::string> errors(static_cast<std::size_t>(threads));
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = cpu_now();
    auto work = [&](int id) {
      std::vector<char> scratch;
      for (std::size_t i; !failed && (i = next++) < chunks.size();) {
        scratch.resize(std::size_t(chunks[i].points) * R);
        px::Status s = dec.value().decode(i, scratch);
        if (!s.ok()) {
          errors[std::size_t(id)] = s.message();
          failed = true;
          return;
        }
        std::memcpy(records.data() + chunks[i].first_point * R, scratch.data(), scratch.size());
      }
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) pool.emplace_back(work, t);
    work(0);
    for (auto& t : pool) t.join();
    walls.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    cpus.push_back(cpu_now() - c0);
    for (const auto& e : errors)
      if (!e.empty()) error = e;
    if (!error.empty()) break;
  }
  if (!error.empty()) {
    std::fprintf(stderr, "%s\n", error.c_str());
    return 1;
  }
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  const double wall = median(walls), cpu = median(cpus);
  px::test::Sha256 sha;
  if (hash) sha.add(records.data(), records.size());
  std::printf(
      "format %d record %zu points %llu chunks %zu sha256 %s seconds %.4f points/s %.0f cpu_seconds %.4f points/cpu_s %.0f "
      "threads %d\n",
      facts->format, R, static_cast<unsigned long long>(facts->count), chunks.size(), hash ? sha.hex().c_str() : "-", wall,
      wall > 0 ? double(facts->count) / wall : 0.0, cpu, cpu > 0 ? double(facts->count) / cpu : 0.0, threads);
  if (!out_path.empty()) std::ofstream(out_path, std::ios::binary).write(records.data(), std::streamsize(records.size()));
  return 0;
}
