// The bounded hand-over between capture (the Synchronizer, one producer at a time) and its
// consumer (inference worker, recorder). All slots are allocated by the constructor; push and pop
// move frame handles and swap vectors, so the steady state allocates nothing.
//
// Overflow policy (RingPolicy, from sync.ring_policy; mvpd/capture/options/options.hpp):
//   kKeepNewest    (`latest`, live use): a one-slot mailbox whatever the capacity asked for. push
//                  never blocks; a set still waiting when the next arrives is released and counted
//                  in `overwritten`. pop hands out the newest set.
//   kBlockProducer (`lossless`, recording and replay): a FIFO of `capacity` slots; push blocks
//                  while it is full; nothing is dropped.
// Invariant checked by the tests: pushed == popped + overwritten + size().
#pragma once

#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <vector>

#include "mvpd/capture/frame.hpp"
#include "mvpd/capture/options/options.hpp"

namespace mvpd::capture {

struct RingStats {
  std::uint64_t pushed = 0;
  std::uint64_t popped = 0;
  // kKeepNewest only: sets released unconsumed because a newer one arrived. (A mailbox never
  // skips on pop, and kBlockProducer never drops, so this is the ring's only loss.)
  std::uint64_t overwritten = 0;
  std::uint64_t rejected = 0;  // pushes after close(): released, not stored
  std::size_t size = 0;
  std::size_t capacity = 0;  // slots: 1 for kKeepNewest
};

class FrameSetRing {
 public:
  // `capacity` >= 1 slots (kBlockProducer; kKeepNewest always has one), each with room for
  // `num_cameras` frames. Allocates every slot now.
  FrameSetRing(std::size_t capacity, int num_cameras, RingPolicy policy);

  FrameSetRing(const FrameSetRing&) = delete;
  FrameSetRing& operator=(const FrameSetRing&) = delete;

  // Producer side. Moves the frames out of `set` (left empty, capacity kept).
  // kBlockProducer: blocks while full. Returns false (set released) once close() was called.
  bool push(FrameSet& set);

  // Consumer side. Waits up to timeout_ms (<0: forever) for a set and swaps it into `out`
  // (whose old frames are released). Returns false on timeout, or when closed and drained.
  bool pop(FrameSet& out, int timeout_ms);

  // Wakes every waiter; later pushes fail, pops drain what is left. Thread-safe, idempotent.
  void close();
  bool closed() const;

  RingStats stats() const;
  RingPolicy policy() const { return policy_; }

 private:
  void move_into_slot(FrameSet& from, FrameSet& slot);

  const RingPolicy policy_;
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
