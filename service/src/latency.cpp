#include "mvpd/service/latency.hpp"

#include <cmath>

namespace mvpd::service {
namespace {

int bucket_of(std::int64_t ns) {
  if (ns < 1000) return 0;
  const double octaves = std::log2(static_cast<double>(ns) / 1000.0);
  const int b = 1 + static_cast<int>(octaves * 8.0);
  return b >= LatencyHistogram::kBuckets ? LatencyHistogram::kBuckets - 1 : b;
}

// Upper edge of a bucket, in ms: conservative percentiles.
double bucket_upper_ms(int b) {
  if (b == 0) return 0.001;
  return 0.001 * std::exp2(static_cast<double>(b) / 8.0);
}

}  // namespace

void LatencyHistogram::record_ns(std::int64_t ns) {
  if (ns < 0) ns = 0;
  buckets_[bucket_of(ns)].fetch_add(1, std::memory_order_relaxed);
  sum_ns_.fetch_add(ns, std::memory_order_relaxed);
  std::int64_t prev = max_ns_.load(std::memory_order_relaxed);
  while (ns > prev && !max_ns_.compare_exchange_weak(prev, ns, std::memory_order_relaxed)) {
  }
}

LatencyHistogram::Summary LatencyHistogram::summary() const {
  std::array<std::uint64_t, kBuckets> counts;
  Summary s;
  for (int i = 0; i < kBuckets; ++i) {
    counts[i] = buckets_[i].load(std::memory_order_relaxed);
    s.count += counts[i];
  }
  s.max_ms = static_cast<double>(max_ns_.load(std::memory_order_relaxed)) / 1e6;
  if (s.count == 0) return s;
  // q: a fraction (mvpd's one convention, see latency.hpp).
  auto percentile = [&](double q) {
    const std::uint64_t rank =
        static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(s.count)));
    std::uint64_t seen = 0;
    for (int i = 0; i < kBuckets; ++i) {
      seen += counts[i];
      if (seen >= rank) return std::min(bucket_upper_ms(i), s.max_ms);
    }
    return s.max_ms;
  };
  s.p50_ms = percentile(0.50);
  s.p99_ms = percentile(0.99);
  return s;
}

void LatencyHistogram::reset() {
  for (auto& b : buckets_) b.store(0, std::memory_order_relaxed);
  max_ns_.store(0, std::memory_order_relaxed);
  sum_ns_.store(0, std::memory_order_relaxed);
}

LatencyHistogram::Buckets LatencyHistogram::buckets() const {
  Buckets b;
  for (int i = 0; i < kBuckets; ++i) {
    b.counts[i] = buckets_[i].load(std::memory_order_relaxed);
    b.count += b.counts[i];
  }
  b.sum_ns = sum_ns_.load(std::memory_order_relaxed);
  return b;
}

}  // namespace mvpd::service
