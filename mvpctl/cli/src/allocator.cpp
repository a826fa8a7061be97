#include "mvpd/cli/allocator.hpp"

#include <limits>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace mvpd::cli {

bool tune_allocator_for_tensors() {
#if defined(__GLIBC__)
  // 32 MiB is the largest mmap threshold glibc accepts on 64-bit (DEFAULT_MMAP_THRESHOLD_MAX);
  // setting it also turns off glibc's own threshold adaptation. Never trim below ~2 GiB of free
  // heap top, and grow the heap in 256 MiB steps (the setting that mattered most in the
  // measurement: 64 MiB steps gave 2.1 it/s, 256 MiB 3.4-4 it/s), so a pass's buffers are
  // reused instead of refaulted.
  bool ok = mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024) == 1;
  ok = mallopt(M_TRIM_THRESHOLD, std::numeric_limits<int>::max()) == 1 && ok;
  ok = mallopt(M_TOP_PAD, 256 * 1024 * 1024) == 1 && ok;
  return ok;
#else
  return true;
#endif
}

}  // namespace mvpd::cli
