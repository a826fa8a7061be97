// Kuhn-Munkres with potentials (shortest augmenting paths), O(n^2 m) for n <= m. The algorithm of
// training/src/hungarian.cpp, with its buffers held by the solver so that the tracker's per-frame
// call does not allocate.
#include "mvpd/base/assignment.hpp"

#include <algorithm>
#include <limits>

namespace mvpd {

std::vector<std::pair<int, int>> linear_sum_assignment(const std::vector<double>& cost, int rows,
                                                       int cols) {
  if (rows <= 0 || cols <= 0) return {};
  AssignmentSolver solver;
  return solver.solve(cost.data(), rows, cols);
}

const std::vector<std::pair<int, int>>& AssignmentSolver::solve(const double* cost, int rows,
                                                                int cols) {
  out_.clear();
  if (rows <= 0 || cols <= 0) return out_;
  // The solver wants n <= m: transpose when there are more rows than columns.
  const bool transposed = rows > cols;
  const int n = transposed ? cols : rows, m = transposed ? rows : cols;
  auto a = [&](int i, int j) {  // 1-based
    return transposed ? cost[static_cast<size_t>(j - 1) * cols + (i - 1)]
                      : cost[static_cast<size_t>(i - 1) * cols + (j - 1)];
  };
  const double inf = std::numeric_limits<double>::infinity();
  u_.assign(n + 1, 0);
  v_.assign(m + 1, 0);
  p_.assign(m + 1, 0);
  way_.assign(m + 1, 0);
  for (int i = 1; i <= n; ++i) {
    p_[0] = i;
    int j0 = 0;
    minv_.assign(m + 1, inf);
    used_.assign(m + 1, 0);
    do {
      used_[j0] = 1;
      const int i0 = p_[j0];
      double delta = inf;
      int j1 = 0;
      for (int j = 1; j <= m; ++j) {
        if (used_[j]) continue;
        const double cur = a(i0, j) - u_[i0] - v_[j];
        if (cur < minv_[j]) {
          minv_[j] = cur;
          way_[j] = j0;
        }
        if (minv_[j] < delta) {
          delta = minv_[j];
          j1 = j;
        }
      }
      for (int j = 0; j <= m; ++j) {
        if (used_[j]) {
          u_[p_[j]] += delta;
          v_[j] -= delta;
        } else {
          minv_[j] -= delta;
        }
      }
      j0 = j1;
    } while (p_[j0] != 0);
    do {
      const int j1 = way_[j0];
      p_[j0] = p_[j1];
      j0 = j1;
    } while (j0 != 0);
  }
  for (int j = 1; j <= m; ++j) {
    if (p_[j] == 0) continue;
    if (transposed)
      out_.emplace_back(j - 1, p_[j] - 1);
    else
      out_.emplace_back(p_[j] - 1, j - 1);
  }
  std::sort(out_.begin(), out_.end());
  return out_;
}

}  // namespace mvpd
