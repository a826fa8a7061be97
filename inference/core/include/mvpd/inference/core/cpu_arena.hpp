// A caching CPU allocator for LibTorch's activations.
//
// Why: glibc serves every block above its mmap threshold (at most 32 MiB, however mallopt is
// set) with a fresh mmap, and the kernel zeroes each of its pages on first touch. The
// released architecture's activations are hundreds of MiB per layer, so a frame set spent
// about as long in the kernel as in the convolutions (50 s system for 69 s user). The arena
// keeps large freed blocks by size and hands them back to the next tensor of that size: in
// steady state a frame set maps no new memory (the bench reports the misses per frame set).
//
// Blocks below kArenaMinBlock go to the system allocator as before (glibc's heap already reuses
// them). Cached memory is bounded (kArenaMaxCachedBytes); beyond it freed blocks are unmapped.
//
// Threading: allocation and release are thread-safe (one mutex, no call-outs while holding it:
// memory is returned to the system after the lock is dropped). install_cpu_arena() may be called
// from any thread, any number of times; the first call installs it for the whole process (the
// arena is never destroyed: tensors may outlive every other object).
#pragma once

#include <cstddef>
#include <cstdint>

namespace mvpd::inference {

inline constexpr std::size_t kArenaMinBlock = std::size_t(1) << 20;        // 1 MiB
inline constexpr std::size_t kArenaMaxCachedBytes = std::size_t(4) << 30;  // 4 GiB

struct CpuArenaStats {
  bool installed = false;
  std::uint64_t hits = 0;        // large allocations served from the cache
  std::uint64_t misses = 0;      // large allocations that mapped new memory
  std::uint64_t small = 0;       // allocations below kArenaMinBlock (system allocator)
  std::size_t cached_bytes = 0;  // free blocks held for reuse
  std::size_t live_bytes = 0;    // large blocks in use
};

// Makes the arena LibTorch's CPU allocator for tensors created from now on. Never fails.
void install_cpu_arena();

// A snapshot of the counters (all zero before install_cpu_arena()).
CpuArenaStats cpu_arena_stats();

}  // namespace mvpd::inference
