// Floating-point summation exactly as numpy 1.x rounds it, so that our metrics equal the official
// Python evaluation bit for bit rather than "to about 1e-15".
//
// numpy's add.reduce over a contiguous float64 axis walks the data in buffer-sized chunks of
// 8192 elements; each chunk goes through pairwise_sum (sequential below 8 elements, eight
// interleaved accumulators up to 128, recursive halving above), and the chunk sums are added to
// the running result in order. np.mean is that sum divided by the element count.
//
// Pure functions; any thread; never fail.
#pragma once

#include <cstddef>
#include <vector>

namespace mvpd::evaluation {

// numpy's pairwise_sum_DOUBLE on data[0..n) (one chunk, no buffering).
double numpy_pairwise_sum(const double* data, std::size_t n);

// np.sum(a) for a 1-D float64 array (chunked by numpy's 8192-element buffer).
double numpy_sum(const double* data, std::size_t n);
inline double numpy_sum(const std::vector<double>& a) {
  return numpy_sum(a.data(), a.size());
}

// np.mean(a): numpy_sum / n; NaN for an empty array (numpy warns and returns nan).
double numpy_mean(const double* data, std::size_t n);
inline double numpy_mean(const std::vector<double>& a) {
  return numpy_mean(a.data(), a.size());
}

}  // namespace mvpd::evaluation
