// Names the calling thread for the kernel (what `top -H`, `ps -L`, gdb, perf and the allocation
// counter of scripts/alloc-count.sh show). Linux keeps 15 characters; longer names are cut.
// Call it first thing in a thread's body: threads it creates inherit the name.
// Thread-safe (it names only the caller), never blocks, never fails (a refused name is ignored:
// names are diagnostics, not behaviour).
#pragma once

#include <pthread.h>

#include <cstddef>
#include <string_view>

namespace mvpd {

inline void set_current_thread_name(std::string_view name) noexcept {
  char buf[16];
  const std::size_t n = name.size() < sizeof buf - 1 ? name.size() : sizeof buf - 1;
  name.copy(buf, n);
  buf[n] = '\0';
  ::pthread_setname_np(::pthread_self(), buf);
}

}  // namespace mvpd
