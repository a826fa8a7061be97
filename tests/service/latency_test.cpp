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

}  // namespace
}  // namespace mvpd::service
