#include "eval/bench.h"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <thread>

#include "core/stats.h"
#include "eval/host_cpu.h"

namespace px {
namespace {

double peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) / 1024.0;  // kilobytes on Linux
}

// The resident set now (MB, as peak_rss_mb): /proc/self/statm's second field, in pages.
double current_rss_mb() {
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  if (!f) return 0.0;
  unsigned long long size = 0, resident = 0;
  const int got = std::fscanf(f, "%llu %llu", &size, &resident);
  std::fclose(f);
  return got == 2 ? double(resident) * double(::sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0) : 0.0;
}

}  // namespace

Floor measure_floor(std::size_t eia_bytes, std::size_t reference_bytes, std::size_t point_bytes) {
  Floor f;
  f.eia_bytes = eia_bytes;
  f.reference_bytes = reference_bytes;
  f.point_bytes = point_bytes;
  const std::size_t total = eia_bytes + reference_bytes + point_bytes;
  std::vector<char> src(total, 1), dst(total, 0);
  std::vector<double> one, two;
  for (int rep = 0; rep < 9; ++rep) {
    auto t0 = std::chrono::steady_clock::now();
    std::memcpy(dst.data(), src.data(), total);
    one.push_back(ms_since(t0));
    t0 = std::chrono::steady_clock::now();
    std::thread t([&] { std::memcpy(dst.data(), src.data(), total / 2); });
    std::memcpy(dst.data() + total / 2, src.data() + total / 2, total - total / 2);
    t.join();
    two.push_back(ms_since(t0));
  }
  f.ms = median(one);
  f.ms_two_threads = median(two);
  return f;
}

std::string cpu_model() {
  std::ifstream f("/proc/cpuinfo");
  for (std::string line; std::getline(f, line);)
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  return "unknown";
}

StatusOr<BenchResult> bench_frames(FramePlacer& frames, FrameRenderer& renderer, int warmup, int timed,
                                   const std::function<void(int, int, double)>& progress,
                                   const std::function<PointPose(int)>& pose) {
  BenchResult b;
  b.rss.every = std::max(1, (timed + 99) / 100);
  const int total = warmup + timed;
  frames.move_on_device(renderer.moves_scene_on_device());
  const HostCpuClock cpu;
  for (int f = 0; f < total; ++f) {
    const auto t0 = std::chrono::steady_clock::now();
    const double cpu0 = cpu.ms();
    if (pose) frames.posed(pose(f));
    StatusOr<PlacedFrame*> got = frames.frame(std::size_t(f));
    if (!got.ok()) return got.status();
    const PlacedFrame& frame = *got.value();
    const StageTimer* stages = &frame.stages;
    if (frame.changed || f == 0 || pose) {
      const PointPose p = pose ? pose(f) : PointPose{};
      // Points made ready off this thread (PlacerSettings::lod) come with their level of detail.
      const FrameReport& r = frame.lod ? renderer.render(*frame.lod, frame.cloud->size(), &frame.stages, p)
                                       : renderer.render(*frame.cloud, frame.changed, &frame.stages, p, frame.motion ? &*frame.motion : nullptr);
      b.points = r.points;
      stages = &r.stages;
    }
    if (const std::optional<CopcReadStats> c = frames.source().copc_read()) {
      if (!b.copc_first) {
        b.copc_first = c;
      } else if (frame.changed) {
        ++b.copc_swaps;
        b.copc_load_ms.push_back(c->load_ms);
        if (f >= warmup) b.copc_swap_ms.push_back(ms_since(t0));
      }
      b.copc_last = c;
      b.copc_nodes_max = std::max(b.copc_nodes_max, c->nodes_read);
      b.copc_points_max = std::max(b.copc_points_max, c->points_read);
    }
    const double ms = ms_since(t0), cpu_ms = cpu.ms() - cpu0;
    if (f >= warmup) {
      b.frame_ms.push_back(ms);
      b.host_cpu_ms.push_back(cpu_ms);
      double device = 0, host = 0;
      for (const auto& [name, t] : stages->stages()) {
        b.stage_ms[name].push_back(t);
        (device_stage(name) ? device : host) += t;
      }
      b.device_ms.push_back(device);
      b.host_ms.push_back(host);
      // The resident set after the frame's time is taken.
      const int i = f - warmup;
      const double mb = current_rss_mb();
      if (i == 0) b.rss.first = mb;
      b.rss.last = mb;
      b.rss.max = std::max(b.rss.max, mb);
      if (i % b.rss.every == 0) b.rss.samples.push_back(mb);
    }
    if (progress) progress(f + 1, total, ms);
  }
  // The last frame rendered's points splatted, asked for once (a backend may leave them on its
  // device, read back only when asked for: not a read-back of every frame's).
  const FrameReport& last = renderer.report();
  b.points_splatted = last.points_splatted;
  if (last.prr) b.prr = *last.prr;  // (a backend's PRR counts read back here, not a frame)
  // The bytes one frame must touch: the EIA, the references (colour + depth), the points.
  const Display& d = renderer.display();
  const int S = renderer.settings().supersample;
  const std::size_t refs = reference_count(renderer.settings().method);
  const std::size_t ref_bytes = refs * std::size_t(d.lenses_x() * S) * std::size_t(d.lenses_y() * S) * 8;
  const Method method = renderer.settings().method;
  const std::size_t per = warps(method) ? refs : method == Method::Prr ? 1 : std::size_t(d.view_count());  // (PRR bins once)
  const std::size_t point_bytes = b.points_splatted / std::max<std::size_t>(1, per) * 32;
  b.peak_rss_mb = peak_rss_mb();
  b.floor = measure_floor(renderer.eia().data.size() * sizeof(Rgba8), ref_bytes, point_bytes);
  b.peak_rss_mb_with_floor = peak_rss_mb();
  return b;
}

}  // namespace px
