#include "mvpd/capture/ring.hpp"

#include <cassert>
#include <chrono>
#include <utility>

namespace mvpd::capture {

FrameSetRing::FrameSetRing(std::size_t capacity, int num_cameras, RingPolicy policy)
    // A mailbox needs one slot: more would only pin frame buffers the consumer never sees.
    : policy_(policy),
      slots_(policy == RingPolicy::kKeepNewest ? 1 : (capacity < 1 ? 1 : capacity)) {
  for (auto& s : slots_) s.frames.resize(static_cast<std::size_t>(num_cameras));
  stats_.capacity = slots_.size();
}

void FrameSetRing::move_into_slot(FrameSet& from, FrameSet& slot) {
  // Swapping keeps both vectors' storage: no allocation, and the slot's stale frames (already
  // released) travel back to the producer's scratch set.
  slot.clear();
  std::swap(slot.frames, from.frames);
  slot.index = from.index;
  slot.timestamp_ns = from.timestamp_ns;
  slot.skew_ns = from.skew_ns;
  slot.emitted_ns = from.emitted_ns;
  slot.scene_index = from.scene_index;
  from.clear();
}

bool FrameSetRing::push(FrameSet& set) {
  std::unique_lock<std::mutex> lock(mutex_);
  assert(set.frames.size() == slots_.front().frames.size());
  if (policy_ == RingPolicy::kBlockProducer) {
    not_full_.wait(lock, [&] { return closed_ || size_ < slots_.size(); });
  }
  if (closed_) {
    ++stats_.rejected;
    lock.unlock();
    set.clear();
    return false;
  }
  if (size_ == slots_.size()) {  // kKeepNewest: the waiting set is replaced
    slots_[head_].clear();
    head_ = (head_ + 1) % slots_.size();
    --size_;
    ++stats_.overwritten;
  }
  move_into_slot(set, slots_[(head_ + size_) % slots_.size()]);
  ++size_;
  ++stats_.pushed;
  lock.unlock();
  not_empty_.notify_one();
  return true;
}

bool FrameSetRing::pop(FrameSet& out, int timeout_ms) {
  std::unique_lock<std::mutex> lock(mutex_);
  auto ready = [&] { return closed_ || size_ > 0; };
  if (timeout_ms < 0) {
    not_empty_.wait(lock, ready);
  } else if (!not_empty_.wait_for(lock, std::chrono::milliseconds(timeout_ms), ready)) {
    return false;
  }
  if (size_ == 0) return false;  // closed and drained
  // A consumer's set may start empty: give it the slot's shape once, so that the swap hands the
  // slot back a vector of the right size (first pop only; no allocation afterwards).
  if (out.frames.size() != slots_[head_].frames.size())
    out.frames.resize(slots_[head_].frames.size());
  move_into_slot(slots_[head_], out);
  head_ = (head_ + 1) % slots_.size();
  --size_;
  ++stats_.popped;
  lock.unlock();
  not_full_.notify_one();
  return true;
}

void FrameSetRing::close() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    closed_ = true;
  }
  not_empty_.notify_all();
  not_full_.notify_all();
}

bool FrameSetRing::closed() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return closed_;
}

RingStats FrameSetRing::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  RingStats s = stats_;
  s.size = size_;
  return s;
}

}  // namespace mvpd::capture
