// LatencyHistogram: the p50/p99 the health line and status topic report.
#include <gtest/gtest.h>

#include <thread>

#include "mvpd/service/latency.hpp"

namespace mvpd::service {
namespace {

// Catches percentiles off by more than one bucket (9 %) or a wrong rank.
TEST(LatencyHistogram, Percentiles) {
  LatencyHistogram h;
  for (int i = 1; i <= 100; ++i)
    h.record_ns(static_cast<std::int64_t>(i) * 1'000'000);  // 1..100 ms
  const auto s = h.summary();
  EXPECT_EQ(s.count, 100u);
  EXPECT_NEAR(s.p50_ms, 50, 50 * 0.09);
  EXPECT_NEAR(s.p99_ms, 99, 99 * 0.09);
  EXPECT_DOUBLE_EQ(s.max_ms, 100);
  h.reset();
  EXPECT_EQ(h.summary().count, 0u);
}

// record() from several threads loses nothing (run under TSan in the tsan preset).
TEST(LatencyHistogram, ConcurrentRecord) {
  LatencyHistogram h;
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&] {
      for (int i = 0; i < 10000; ++i) h.record_ns(5'000'000 + i);
    });
  for (auto& t : threads) t.join();
  EXPECT_EQ(h.summary().count, 40000u);
}

// The raw buckets /metrics turns into Prometheus buckets: the samples below 2^k us are exactly
// buckets 0..8k, and the sum is exact. Catches an off-by-one at the octave edges /metrics relies
// on (le = 2^k us) and a sum that is not kept.
TEST(LatencyHistogram, BucketsForExposition) {
  LatencyHistogram h;
  for (const std::int64_t ns : {500, 1'500, 2'047'000, 2'049'000, 3'000'000}) h.record_ns(ns);
  const auto b = h.buckets();
  EXPECT_EQ(b.count, 5u);
  EXPECT_EQ(b.sum_ns, 500 + 1'500 + 2'047'000 + 2'049'000 + 3'000'000);
  auto below_octave = [&](int k) {
    std::uint64_t n = 0;
    for (int i = 0; i <= 8 * k; ++i) n += b.counts[static_cast<std::size_t>(i)];
    return n;
  };
  EXPECT_EQ(below_octave(0), 1u);   // < 1 us
  EXPECT_EQ(below_octave(1), 2u);   // < 2 us
  EXPECT_EQ(below_octave(11), 3u);  // < 2048 us
  EXPECT_EQ(below_octave(12), 5u);  // < 4096 us
  h.reset();
  EXPECT_EQ(h.buckets().sum_ns, 0);
}

}  // namespace
}  // namespace mvpd::service
