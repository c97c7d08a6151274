// A module with thread-local storage of its own, loaded by dlopen: glibc gives each thread
// its block of it on first use, malloc'd (dynamic TLS), as it does for Mesa's driver and
// every library the GL and window code open at run time. See dynamic_tls_at_exit.cpp.
#include <cstdlib>

// Exported, so the compiler keeps every store to it (a static one, never read, is optimised away
// with the malloc, and the module then has no TLS to take).
extern "C" {
thread_local void* px_dynamic_tls_held = nullptr;
}

// Keeps a heap block reachable only through this thread's dynamic TLS.
extern "C" void px_dynamic_tls_hold() { px_dynamic_tls_held = std::malloc(1000); }
