// TEMPORARY (issue 12, helper T2): a copy of training/src/hungarian.cpp's solver under the
// declaration another helper adds as base/include/mvpd/base/assignment.hpp
// (mvpd::linear_sum_assignment, scipy semantics). evaluation/CMakeLists.txt compiles this file
// only while that header does not exist; the lead deletes it at merge.
#include <algorithm>
#include <limits>
#include <utility>
#include <vector>

namespace mvpd {

std::vector<std::pair<int, int>> linear_sum_assignment(const std::vector<double>& cost, int rows,
                                                       int cols);

// Kuhn-Munkres with potentials (shortest augmenting paths), O(n^2 m) for n <= m.
std::vector<std::pair<int, int>> linear_sum_assignment(const std::vector<double>& cost, int rows,
                                                       int cols) {
  std::vector<std::pair<int, int>> out;
  if (rows <= 0 || cols <= 0) return out;
  // The solver wants n <= m: transpose when there are more rows than columns.
  const bool transposed = rows > cols;
  const int n = transposed ? cols : rows, m = transposed ? rows : cols;
  auto a = [&](int i, int j) {  // 1-based
    return transposed ? cost[static_cast<size_t>(j - 1) * cols + (i - 1)]
                      : cost[static_cast<size_t>(i - 1) * cols + (j - 1)];
  };
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> u(n + 1, 0), v(m + 1, 0);
  std::vector<int> p(m + 1, 0), way(m + 1, 0);
  for (int i = 1; i <= n; ++i) {
    p[0] = i;
    int j0 = 0;
    std::vector<double> minv(m + 1, inf);
    std::vector<char> used(m + 1, 0);
    do {
      used[j0] = 1;
      const int i0 = p[j0];
      double delta = inf;
      int j1 = 0;
      for (int j = 1; j <= m; ++j) {
        if (used[j]) continue;
        const double cur = a(i0, j) - u[i0] - v[j];
        if (cur < minv[j]) {
          minv[j] = cur;
          way[j] = j0;
        }
        if (minv[j] < delta) {
          delta = minv[j];
          j1 = j;
        }
      }
      for (int j = 0; j <= m; ++j) {
        if (used[j]) {
          u[p[j]] += delta;
          v[j] -= delta;
        } else {
          minv[j] -= delta;
        }
      }
      j0 = j1;
    } while (p[j0] != 0);
    do {
      const int j1 = way[j0];
      p[j0] = p[j1];
      j0 = j1;
    } while (j0 != 0);
  }
  for (int j = 1; j <= m; ++j) {
    if (p[j] == 0) continue;
    if (transposed)
      out.emplace_back(j - 1, p[j] - 1);
    else
      out.emplace_back(p[j] - 1, j - 1);
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace mvpd
