// The median of a small range of numbers, in place: what the appearance describer (a bone's
// colour over its samples and views) and the tracker (the colour distance over bones) take, so
// that a few outliers do not move the result.
//
// Pure computation: no allocation, no I/O, never blocks, throws nothing (for arithmetic types).
#pragma once

#include <algorithm>
#include <iterator>

namespace mvpd {

// The median of [first, last), which must not be empty: the middle value, or the mean of the two
// middle values for an even count. Reorders the range (std::nth_element, O(n)).
template <typename RandomIt>
typename std::iterator_traits<RandomIt>::value_type median_in_place(RandomIt first, RandomIt last) {
  using T = typename std::iterator_traits<RandomIt>::value_type;
  const auto n = last - first;
  const RandomIt mid = first + n / 2;
  std::nth_element(first, mid, last);
  const T upper = *mid;
  if (n % 2 != 0) return upper;
  // nth_element leaves the lower half before `mid`: its largest is the other middle value.
  return (upper + *std::max_element(first, mid)) / T(2);
}

}  // namespace mvpd
