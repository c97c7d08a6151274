// LeakSanitizer at the exit of a process whose live threads hold dynamic TLS blocks.
//
// GCC 12's sanitizer runtime (Debian 12's) intercepts __tls_get_addr and takes a dynamic
// TLS block that starts 16 bytes into a page for one with a glibc 2.19 header, reading the
// two words before it (the allocator's chunk header) as the block's address and size. The
// leak check's tracer then scans that range and dies: "Tracer caught signal 11", "LeakSanitizer
// has encountered a fatal error", after every test of the process passed. Whether a block lands
// there is the allocator's chance, so it came and went in the GL and window tests (`view` under
// Xvfb, in CI). tools/test-sanitized.sh runs the suite with intercept_tls_get_addr=0, which
// leaves dynamic TLS to be found through each thread's DTV like any other heap block.
//
// This program makes the case certain: 64 threads each take a small block of a dlopen'd
// module's TLS, keep a heap block reachable only from it, and are alive when the process
// exits. It passes with the suite's options (no crash; the blocks held in dynamic TLS are not
// reported leaked) and fails without intercept_tls_get_addr=0: the tracer's crash, every run
// here (the blocks are small, and each thread's first lands 16 bytes into a page).
//   dynamic_tls_at_exit MODULE.so
#include <dlfcn.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <thread>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: dynamic_tls_at_exit MODULE.so\n");
    return 2;
  }
  void* module = dlopen(argv[1], RTLD_NOW);
  if (!module) {
    std::fprintf(stderr, "dynamic_tls_at_exit: %s\n", dlerror());
    return 2;
  }
  auto hold = reinterpret_cast<void (*)()>(dlsym(module, "px_dynamic_tls_hold"));
  if (!hold) {
    std::fprintf(stderr, "dynamic_tls_at_exit: %s has no px_dynamic_tls_hold\n", argv[1]);
    return 2;
  }
  constexpr int kThreads = 64;
  static std::atomic<int> holding{0};
  for (int t = 0; t < kThreads; ++t) {
    // Detached and asleep for good: each thread is alive, its TLS in place, when main returns.
    std::thread([hold] {
      hold();
      holding.fetch_add(1);
      for (;;) std::this_thread::sleep_for(std::chrono::hours(1));
    }).detach();
  }
  while (holding.load() < kThreads) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  std::printf("%d threads hold dynamic TLS at exit\n", kThreads);
  return 0;  // the leak check runs after this, with every thread alive
}
