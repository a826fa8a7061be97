// Fixed-memory latency statistics: a log-scaled histogram from 1 us to ~100 s, so p50/p99 can be
// reported forever without keeping samples. record() is wait-free (relaxed atomics) and may be
// called from any thread; snapshot()/reset() from one reporting thread.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>

namespace mvpd::service {

class LatencyHistogram {
 public:
  static constexpr int kBuckets = 200;  // 8 buckets per octave from 1 us

  void record_ns(std::int64_t ns);

  // Percentiles use mvpd's one convention, the quantile as a fraction (p50 = 0.5, p99 = 0.99), as
  // mvpd::cli::percentile does for sample vectors. Here they are the nearest rank (ceil(q * n))
  // read off the buckets' upper edges (at most the true maximum): conservative, never low.
  struct Summary {
    std::uint64_t count = 0;
    double p50_ms = 0;
    double p99_ms = 0;
    double max_ms = 0;
  };
  // Summary of what was recorded since the last reset().
  Summary summary() const;
  void reset();

  // The raw buckets, for exposition (Prometheus histograms). Bucket 0 holds samples under 1 us;
  // bucket b >= 1 holds [2^((b-1)/8), 2^(b/8)) us, so the samples below 2^k us are exactly
  // buckets 0..8k. Each count is exact; the set is not one atomic snapshot (see summary()).
  struct Buckets {
    std::array<std::uint64_t, kBuckets> counts{};
    std::uint64_t count = 0;
    std::int64_t sum_ns = 0;  // of every sample recorded since the last reset()
  };
  Buckets buckets() const;

 private:
  std::array<std::atomic<std::uint64_t>, kBuckets> buckets_{};
  std::atomic<std::int64_t> max_ns_{0};
  std::atomic<std::int64_t> sum_ns_{0};
};

}  // namespace mvpd::service
