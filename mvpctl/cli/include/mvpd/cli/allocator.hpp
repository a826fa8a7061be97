// Process-wide heap tuning for tensor workloads, called first thing by mvpd and mvpctl-model (the
// light mvpctl and mvpctl-capture run no tensors and keep glibc's defaults).
//
// LibTorch's CPU allocator takes every tensor buffer from malloc and returns it at once. With
// glibc's defaults each multi-megabyte buffer is its own mmap, unmapped again on free, so every
// forward (and backward) pass faults its whole working set back in, page by page: on the 2-core
// dev machine half the CPU time of a training step went to the kernel (top: 50 % sy), and a
// training step ran 1.5-2.2 it/s instead of ~4 it/s (docs/performance.md). Serving buffers up to
// glibc's largest mmap threshold from the heap and keeping freed heap memory mapped makes the
// steady state fault-free; the price is that the process keeps its peak working set resident.
//
// Thread context: call once, before any other thread starts (mallopt is not synchronised with
// concurrent allocation). Never blocks. Returns false if glibc rejected a setting (other C
// libraries: no-op, true).
#pragma once

namespace mvpd::cli {

bool tune_allocator_for_tensors();

}  // namespace mvpd::cli
