// HostCpuClock (src/eval/host_cpu.h): the host's own threads' CPU time, the calling thread's
// and TBB's workers', without another thread's (a driver's) or any wait.
#include "eval/host_cpu.h"

#include <gtest/gtest.h>
#include <time.h>

#include <atomic>
#include <chrono>
#include <thread>

#include <tbb/parallel_for.h>

namespace px {
namespace {

double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) * 1e3 + double(ts.tv_nsec) * 1e-6;
}

// Keeps this thread busy for ms of its own CPU time.
void spin_cpu(double ms) {
  const double until = thread_cpu_ms() + ms;
  std::atomic<unsigned> sink{0};
  while (thread_cpu_ms() < until) sink.fetch_add(1, std::memory_order_relaxed);
}

TEST(HostCpuClock, CountsTheCallingThreadsCpuAndNotItsWaits) {
  const HostCpuClock clock;
  const double t0 = clock.ms();
  spin_cpu(60);
  const double busy = clock.ms() - t0;
  EXPECT_GE(busy, 59.0);
  EXPECT_LT(busy, 120.0);  // (what else this thread ran in the meantime: a few ms)
  const double t1 = clock.ms();
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_LT(clock.ms() - t1, 10.0);  // a wait is no CPU
}

TEST(HostCpuClock, CountsTbbsWorkersButNotAnotherThread) {
  const HostCpuClock clock;
  // Another thread's CPU (as a driver's shader threads run while the host waits): not counted.
  const double t0 = clock.ms();
  std::thread other([] { spin_cpu(80); });
  other.join();
  EXPECT_LT(clock.ms() - t0, 10.0);
  // Work on TBB's workers: each task spins for 20 ms of its thread's CPU, 16 of them: 320 ms
  // of CPU on whichever threads ran them, workers or this one, all counted.
  const double t1 = clock.ms();
  tbb::parallel_for(0, 16, [](int) { spin_cpu(20); }, tbb::simple_partitioner());
  const double tasks = clock.ms() - t1;
  EXPECT_GE(tasks, 16 * 20.0 - 1.0);
  EXPECT_LT(tasks, 16 * 20.0 * 2);  // (and what workers spin while they wait for work)
}

}  // namespace
}  // namespace px
