// The one clock every mvpd module stamps with: CLOCK_MONOTONIC in nanoseconds. Frames, frame
// sets, pose frames and latency histograms all use it, so differences across modules are valid.
// Thread-safe, never blocks, never fails.
#pragma once

#include <cstdint>
#include <ctime>

namespace mvpd {

inline std::int64_t monotonic_ns() noexcept {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000LL + ts.tv_nsec;
}

}  // namespace mvpd
