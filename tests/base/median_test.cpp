// mvpd::median_in_place: the middle value, or the mean of the two middle ones.
#include <gtest/gtest.h>

#include <vector>

#include "mvpd/base/median.hpp"

// Catches an even count answered with one of the two middle values (a bias the tracker's colour
// distance and the describer's bone colours would carry), and an odd count averaged.
TEST(Median, OddEvenAndSingle) {
  std::vector<double> odd = {5, 1, 4, 2, 3};
  EXPECT_DOUBLE_EQ(mvpd::median_in_place(odd.begin(), odd.end()), 3);
  std::vector<double> even = {10, 1, 7, 3};
  EXPECT_DOUBLE_EQ(mvpd::median_in_place(even.begin(), even.end()), 5);
  float one[] = {0.25f};
  EXPECT_FLOAT_EQ(mvpd::median_in_place(one, one + 1), 0.25f);
  float two[] = {0.75f, 0.25f};
  EXPECT_FLOAT_EQ(mvpd::median_in_place(two, two + 2), 0.5f);
  // An outlier does not move it.
  std::vector<double> outlier = {0.02, 0.03, 0.01, 0.9, 0.02};
  EXPECT_DOUBLE_EQ(mvpd::median_in_place(outlier.begin(), outlier.end()), 0.02);
}
