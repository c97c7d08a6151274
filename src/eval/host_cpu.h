// The CPU time of the host's own threads, for the host's part of a frame on a device whose
// driver runs work on threads of its own (llvmpipe runs the shaders on worker threads while
// the host waits): the thread that made the clock and every TBB worker that has entered the
// task arena since, each on its own CPU clock (pthread_getcpuclockid). A driver's threads
// are not among them, and neither is any wait: a read-back blocked on the device's work,
// a fence, a condition variable.
#pragma once

#include <memory>

namespace px {

class HostCpuClock {
 public:
  HostCpuClock();  // counts the calling thread, and starts observing TBB's workers
  ~HostCpuClock();
  HostCpuClock(const HostCpuClock&) = delete;
  HostCpuClock& operator=(const HostCpuClock&) = delete;
  // The CPU milliseconds those threads have run, summed (each since it started); a thread
  // that has ended counts what it had run when last read.
  double ms() const;

 private:
  struct Threads;
  std::unique_ptr<Threads> threads_;
};

}  // namespace px
