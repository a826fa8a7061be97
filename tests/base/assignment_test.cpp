// mvpd::linear_sum_assignment and AssignmentSolver (scipy semantics; shared by training's matcher,
// the tracker and the tracking metrics) on hand-solved cases and against brute force.
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>

#include "mvpd/base/assignment.hpp"

using mvpd::AssignmentSolver;
using mvpd::linear_sum_assignment;
using Pairs = std::vector<std::pair<int, int>>;

namespace {

double total(const std::vector<double>& c, int cols, const Pairs& p) {
  double s = 0;
  for (auto [r, k] : p) s += c[r * cols + k];
  return s;
}

// Minimum over all injective row->col (rows <= cols) or col->row maps.
double brute(const std::vector<double>& c, int rows, int cols) {
  const int n = std::min(rows, cols), m = std::max(rows, cols);
  std::vector<int> idx(m);
  std::iota(idx.begin(), idx.end(), 0);
  double best = 1e300;
  do {
    double s = 0;
    for (int i = 0; i < n; ++i) s += rows <= cols ? c[i * cols + idx[i]] : c[idx[i] * cols + i];
    best = std::min(best, s);
  } while (std::next_permutation(idx.begin(), idx.end()));
  return best;
}

}  // namespace

// Catches a greedy solver (row by row cheapest free column: 1 + 4 + 9 = 14).
TEST(Assignment, SquareHandCase) {
  // c[i][j] = (i + 1)(j + 1): by the rearrangement inequality the optimum pairs opposite orders,
  // 1*3 + 2*2 + 3*1 = 10.
  const std::vector<double> c = {1, 2, 3, 2, 4, 6, 3, 6, 9};
  const auto p = linear_sum_assignment(c, 3, 3);
  ASSERT_EQ(p.size(), 3u);
  EXPECT_DOUBLE_EQ(total(c, 3, p), 10.0);
  const std::vector<double> d = {4, 1, 3, 2, 0, 5, 3, 2, 2};
  // scipy: rows [0 1 2] -> cols [1 0 2], cost 1 + 2 + 2 = 5.
  EXPECT_EQ(linear_sum_assignment(d, 3, 3), (Pairs{{0, 1}, {1, 0}, {2, 2}}));
}

// More rows than columns (training's matcher: predictions x targets; the tracker: tracks x
// detections). Catches the transposed branch returning (col, row) pairs or unsorted rows.
TEST(Assignment, MoreRowsThanColumns) {
  const std::vector<double> c = {5, 9, 1, 8, 7, 2, 0.5, 0.4};
  // Best: {1->0 (1), 3->1 (0.4)} = 1.4, vs {3->0 (0.5), 2->1 (2)} = 2.5.
  EXPECT_EQ(linear_sum_assignment(c, 4, 2), (Pairs{{1, 0}, {3, 1}}));
}

// Catches the untransposed branch mapping columns wrongly when columns outnumber rows.
TEST(Assignment, MoreColumnsThanRows) {
  const std::vector<double> c = {3, 1, 2, 9, 1, 5, 7, 0};
  EXPECT_EQ(linear_sum_assignment(c, 2, 4), (Pairs{{0, 1}, {1, 3}}));
}

// Negative costs (training's focal class cost is negative), a single row or column, empty input:
// catches a solver that assumes non-negative costs or indexes an empty matrix.
TEST(Assignment, NegativeAndDegenerate) {
  EXPECT_EQ(linear_sum_assignment({-1, -3, -2}, 1, 3), (Pairs{{0, 1}}));
  EXPECT_EQ(linear_sum_assignment({-1, -3, -2}, 3, 1), (Pairs{{1, 0}}));
  EXPECT_TRUE(linear_sum_assignment({}, 0, 3).empty());
  EXPECT_TRUE(linear_sum_assignment({}, 3, 0).empty());
}

// Random matrices against brute force: catches any non-optimal augmenting step.
TEST(Assignment, MatchesBruteForce) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-2, 5);
  for (int trial = 0; trial < 200; ++trial) {
    const int rows = 1 + trial % 6, cols = 1 + (trial / 6) % 5;
    std::vector<double> c(rows * cols);
    for (auto& x : c) x = u(rng);
    const auto p = linear_sum_assignment(c, rows, cols);
    ASSERT_EQ(static_cast<int>(p.size()), std::min(rows, cols));
    std::vector<int> used_r(rows), used_c(cols);
    for (auto [r, k] : p) {
      EXPECT_EQ(used_r[r]++, 0);
      EXPECT_EQ(used_c[k]++, 0);
    }
    EXPECT_NEAR(total(c, cols, p), brute(c, rows, cols), 1e-9) << rows << "x" << cols;
  }
}

// One solver reused across problems of changing shape gives exactly what a fresh call gives:
// catches workspace (potentials, the matching) left over from the previous, larger problem.
TEST(Assignment, ReusedSolverMatchesFreshCalls) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0, 10);
  AssignmentSolver solver;
  for (int trial = 0; trial < 300; ++trial) {
    const int rows = 1 + static_cast<int>(rng() % 7), cols = 1 + static_cast<int>(rng() % 7);
    std::vector<double> c(rows * cols);
    for (auto& x : c) x = u(rng);
    const Pairs reused = solver.solve(c.data(), rows, cols);
    EXPECT_EQ(reused, linear_sum_assignment(c, rows, cols)) << rows << "x" << cols;
  }
  EXPECT_TRUE(solver.solve(nullptr, 0, 4).empty());
}
