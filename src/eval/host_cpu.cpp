#include "eval/host_cpu.h"

#include <pthread.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

#include <mutex>
#include <vector>

#include <tbb/task_scheduler_observer.h>

namespace px {

struct HostCpuClock::Threads : tbb::task_scheduler_observer {
  struct Thread {
    long tid = 0;
    clockid_t clock{};
    mutable double last_ms = 0;  // what it had run when last read
  };
  mutable std::mutex mutex;
  std::vector<Thread> threads;

  Threads() {
    add();           // the calling thread
    observe(true);   // and each worker as it enters the arena (this thread again, once: add keeps one)
  }
  ~Threads() override { observe(false); }
  void on_scheduler_entry(bool) override { add(); }

  void add() {
    const long tid = long(::syscall(SYS_gettid));
    clockid_t clock;
    if (pthread_getcpuclockid(pthread_self(), &clock) != 0) return;
    std::lock_guard lock(mutex);
    for (const Thread& t : threads)
      if (t.tid == tid) return;
    threads.push_back({tid, clock, 0});
  }
  double ms() const {
    std::lock_guard lock(mutex);
    double sum = 0;
    for (const Thread& t : threads) {
      timespec ts{};
      if (clock_gettime(t.clock, &ts) == 0) t.last_ms = double(ts.tv_sec) * 1e3 + double(ts.tv_nsec) * 1e-6;
      sum += t.last_ms;
    }
    return sum;
  }
};

HostCpuClock::HostCpuClock() : threads_(std::make_unique<Threads>()) {}
HostCpuClock::~HostCpuClock() = default;
double HostCpuClock::ms() const { return threads_->ms(); }

}  // namespace px
