#include "mvpd/evaluation/numpy_sum.hpp"

#include <algorithm>
#include <limits>

namespace mvpd::evaluation {
namespace {

// numpy/core/src/umath/loops_utils.h.src: PW_BLOCKSIZE and the 8-way unrolled block.
constexpr std::size_t kBlock = 128;
// The default ufunc buffer size (np.getbufsize()): reductions are fed to the loop in such chunks.
constexpr std::size_t kBufferSize = 8192;

}  // namespace

double numpy_pairwise_sum(const double* a, std::size_t n) {
  if (n < 8) {
    double res = 0.0;
    for (std::size_t i = 0; i < n; ++i) res += a[i];
    return res;
  }
  if (n <= kBlock) {
    double r[8];
    for (std::size_t j = 0; j < 8; ++j) r[j] = a[j];
    std::size_t i = 8;
    for (; i < n - (n % 8); i += 8) {
      for (std::size_t j = 0; j < 8; ++j) r[j] += a[i + j];
    }
    double res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
    for (; i < n; ++i) res += a[i];
    return res;
  }
  std::size_t n2 = n / 2;
  n2 -= n2 % 8;
  return numpy_pairwise_sum(a, n2) + numpy_pairwise_sum(a + n2, n - n2);
}

double numpy_sum(const double* a, std::size_t n) {
  double res = 0.0;
  for (std::size_t start = 0; start < n; start += kBufferSize) {
    res += numpy_pairwise_sum(a + start, std::min(kBufferSize, n - start));
  }
  return res;
}

double numpy_mean(const double* a, std::size_t n) {
  if (n == 0) return std::numeric_limits<double>::quiet_NaN();
  return numpy_sum(a, n) / static_cast<double>(n);
}

}  // namespace mvpd::evaluation
