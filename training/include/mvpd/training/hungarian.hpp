// Minimum-cost assignment (scipy.optimize.linear_sum_assignment semantics), the matcher's
// solver. LibTorch-free, pure, thread-safe.
#pragma once

#include <utility>
#include <vector>

namespace mvpd::training {

// `cost` is row-major rows x cols. Returns min(rows, cols) pairs (row, col), sorted by row,
// minimising the summed cost; every row and column used at most once. Costs must be finite.
std::vector<std::pair<int, int>> linear_sum_assignment(const std::vector<double>& cost, int rows,
                                                       int cols);

}  // namespace mvpd::training
