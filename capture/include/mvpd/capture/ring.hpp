// The bounded hand-over between capture (the Synchronizer, one producer at a time) and its
// consumer (inference worker, recorder). All slots are allocated by the constructor; push and pop
// move frame handles and swap vectors, so the steady state allocates nothing.
//
// Overflow policy (from sync.ring_policy):
//   kLatest   live use: push never blocks; when full the oldest set is overwritten. pop hands out
//             the newest set and discards every older one. Each overwritten or discarded set
//             counts in `dropped`.
//   kLossless recording and replay: push blocks while the ring is full; nothing is dropped.
// Invariant checked by the tests: pushed == popped + dropped + size().
#pragma once

#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <vector>

#include "mvpd/capture/frame.hpp"
#include "mvpd/config/rig.hpp"

namespace mvpd::capture {

struct RingStats {
  std::uint64_t pushed = 0;
  std::uint64_t popped = 0;
  std::uint64_t dropped = 0;  // overwritten (push) or skipped over (pop), latest policy only
  std::size_t size = 0;
  std::size_t capacity = 0;
};

class FrameSetRing {
 public:
  // capacity >= 1 slots, each with room for `num_cameras` frames and `max_persons` poses.
  FrameSetRing(std::size_t capacity, int num_cameras, config::RingPolicy policy,
               int max_persons = 8);

  FrameSetRing(const FrameSetRing&) = delete;
  FrameSetRing& operator=(const FrameSetRing&) = delete;

  // Producer side. Moves the frames out of `set` (left empty, capacity kept).
  // kLossless: blocks while full. Returns false (set released) once close() was called.
  bool push(FrameSet& set);

  // Consumer side. Waits up to timeout_ms (<0: forever) for a set and swaps it into `out`
  // (whose old frames are released). Returns false on timeout, or when closed and drained.
  bool pop(FrameSet& out, int timeout_ms);

  // Wakes every waiter; later pushes fail, pops drain what is left. Thread-safe, idempotent.
  void close();
  bool closed() const;

  RingStats stats() const;
  config::RingPolicy policy() const { return policy_; }

 private:
  void move_into_slot(FrameSet& from, FrameSet& slot);

  const config::RingPolicy policy_;
  mutable std::mutex mutex_;
  std::condition_variable not_empty_;
  std::condition_variable not_full_;
  std::vector<FrameSet> slots_;
  std::size_t head_ = 0;  // oldest
  std::size_t size_ = 0;
  bool closed_ = false;
  RingStats stats_;
};

}  // namespace mvpd::capture
