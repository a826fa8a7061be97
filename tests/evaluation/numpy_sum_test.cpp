#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "mvpd/evaluation/numpy_sum.hpp"

namespace ev = mvpd::evaluation;

// Catches a plain left-to-right sum where numpy sums pairwise: for these 9 values numpy's
// np.sum returns 6.0 (eight accumulators: (1 + 1e16) loses the 1 only once), while a sequential
// loop loses every 1 and returns 0.0. Both values checked with numpy 1.24.
TEST(NumpySum, EightAccumulatorsDifferFromSequential) {
  const std::vector<double> a{1, 1e16, 1, 1, 1, 1, 1, 1, -1e16};
  double sequential = 0.0;
  for (double v : a) sequential += v;
  EXPECT_EQ(sequential, 0.0);
  EXPECT_EQ(ev::numpy_sum(a), 6.0);
}

// Catches pairwise summation applied below 8 elements (numpy sums those sequentially).
TEST(NumpySum, ShortArraysAreSequential) {
  const std::vector<double> a{1e16, 1, 1, 1, 1, 1, 1};
  double sequential = 0.0;
  for (double v : a) sequential += v;
  EXPECT_EQ(ev::numpy_sum(a), sequential);
  EXPECT_EQ(ev::numpy_sum(a), 1e16);
}

// Catches a wrong block split above 128 elements: with 1e16 leading the first half, the exact
// grouping decides which 1s survive.
TEST(NumpySum, RecursionSplitsAtMultiplesOfEight) {
  // 136 elements: split at n2 = 68 - 68 % 8 = 64. The first half is 1e16 and 63 ones
  // (pairwise: accumulator 0 loses its seven 1s, the other seven keep 8 each: 56, and the
  // remainder adds nothing), the second half is 72 ones = 72 exactly.
  std::vector<double> a(136, 1.0);
  a[0] = 1e16;
  const double first = 1e16 + 56.0;
  EXPECT_EQ(ev::numpy_pairwise_sum(a.data(), 64), first);
  EXPECT_EQ(ev::numpy_sum(a), first + 72.0);
}

// Catches a missing 8192-element buffer chunking: numpy feeds a long reduction to pairwise_sum
// in 8192-element chunks, so for these 9000 values np.sum (numpy 1.24) returns
// 0x1.30313d0ef5be3p+28 while one pairwise_sum over all 9000 gives ...be0p+28.
TEST(NumpySum, LongArraysAreChunkedLikeNumpy) {
  std::vector<double> a;
  for (int k = 0; k < 9000; ++k) {
    a.push_back(std::ldexp((((k * 7919) % 1000) - 500.5) / ((k % 13) + 1), (k * 31) % 40 - 20));
  }
  EXPECT_EQ(ev::numpy_sum(a), 0x1.30313d0ef5be3p+28);
  EXPECT_EQ(ev::numpy_pairwise_sum(a.data(), a.size()), 0x1.30313d0ef5be0p+28);
}

// np.mean of an empty array is nan (numpy warns); callers rely on the NaN to lose argmin ties.
TEST(NumpySum, MeanOfEmptyIsNan) {
  EXPECT_TRUE(std::isnan(ev::numpy_mean(nullptr, 0)));
  const std::vector<double> a{1, 2, 3, 4};
  EXPECT_EQ(ev::numpy_mean(a), 2.5);
}
