// Minimum-cost assignment with scipy.optimize.linear_sum_assignment semantics: the solver that
// training's matcher and the tracker's association share (Kuhn-Munkres with potentials, shortest
// augmenting paths, O(n^2 m) for n = min(rows, cols), m = max(rows, cols)).
//
// Pure computation: no locks, no I/O, never blocks. Costs must be finite (NaN or infinity give an
// unspecified assignment); callers that need "forbidden" pairs give them a large finite cost and
// drop such pairs from the result (what the tracker's gating does).
#pragma once

#include <utility>
#include <vector>

namespace mvpd {

// `cost` is row-major rows x cols. Returns min(rows, cols) pairs (row, col), sorted by row,
// minimising the summed cost; every row and column used at most once. Empty when rows or cols is
// 0. Thread-safe (no shared state); allocates its result and workspace on every call.
std::vector<std::pair<int, int>> linear_sum_assignment(const std::vector<double>& cost, int rows,
                                                       int cols);

// The same algorithm with a workspace kept between calls, for per-frame use: once its buffers
// have grown to the largest problem seen, solve() allocates nothing. Not thread-safe: one
// instance per thread.
class AssignmentSolver {
 public:
  // `cost` points at rows * cols row-major finite values. The returned reference is valid until
  // the next solve() on this instance. Same pairs, same order as linear_sum_assignment().
  const std::vector<std::pair<int, int>>& solve(const double* cost, int rows, int cols);

 private:
  std::vector<double> u_, v_, minv_;
  std::vector<int> p_, way_;
  std::vector<char> used_;
  std::vector<std::pair<int, int>> out_;
};

}  // namespace mvpd
