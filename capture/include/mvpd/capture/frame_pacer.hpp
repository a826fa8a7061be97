// The timing of the synthetic cameras (the people and the ChArUco scenes).
// Frame k of a scene is due at epoch + k * period on CLOCK_MONOTONIC. A camera that fell behind
// (its consumer blocked it) skips to the current frame, as a real sensor would: the sequence gap
// counts the lost frames as drops.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>

#include "mvpd/base/clock.hpp"
#include "mvpd/base/result.hpp"

namespace mvpd::capture {

class FramePacer {
 public:
  // The next frame is the first one due after now. Camera thread (do_start). Never fails.
  void start(std::int64_t epoch_ns, std::int64_t period_ns) {
    std::lock_guard<std::mutex> lock(mutex_);
    interrupted_ = false;
    const std::int64_t now = monotonic_ns();
    next_index_ = now <= epoch_ns ? 0 : (now - epoch_ns) / period_ns + 1;
  }

  // Wakes a waiting next(), which then returns kTimeout. Any thread.
  void interrupt() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      interrupted_ = true;
    }
    cv_.notify_all();
  }

  // Blocks until the next frame is due and returns its index (consumed). kTimeout when it is not
  // due within timeout_ms, or interrupt() was called. Frames skipped because the camera fell
  // behind are added to `drops`. Camera thread.
  Result<std::int64_t> next(std::int64_t epoch_ns, std::int64_t period_ns, int timeout_ms,
                            std::atomic<std::uint64_t>& drops) {
    const std::int64_t now = monotonic_ns();
    std::unique_lock<std::mutex> lock(mutex_);
    const std::int64_t current = now < epoch_ns ? 0 : (now - epoch_ns) / period_ns;
    if (current > next_index_) {
      drops.fetch_add(static_cast<std::uint64_t>(current - next_index_), std::memory_order_relaxed);
      next_index_ = current;
    }
    const std::int64_t due = epoch_ns + next_index_ * period_ns;
    if (due > now) {
      if (due - now > static_cast<std::int64_t>(timeout_ms) * 1000000) {
        cv_.wait_for(lock, std::chrono::milliseconds(timeout_ms), [&] { return interrupted_; });
        interrupted_ = false;
        return make_error(ErrorCode::kTimeout, "next frame not due yet");
      }
      if (cv_.wait_until(lock, std::chrono::steady_clock::time_point(std::chrono::nanoseconds(due)),
                         [&] { return interrupted_; })) {
        interrupted_ = false;
        return make_error(ErrorCode::kTimeout, "interrupted");
      }
    }
    return next_index_++;
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  bool interrupted_ = false;
  std::int64_t next_index_ = 0;
};

}  // namespace mvpd::capture
