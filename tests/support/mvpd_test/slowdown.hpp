#pragma once
// How many times slower than the release build this tree runs our code: 1, or the sanitizer
// trees' factor (MVPD_TEST_TIMEOUT_SCALE in tests/CMakeLists.txt, which scales ctest's limits
// by the same number). A test that bounds how long a behaviour may take (a daemon stops within
// 2 s of SIGTERM) states the release bound and multiplies it by this, so that the instrumented
// forward pass in flight does not fail a bound meant for the product. Speed itself is measured
// in benchmarks, never here.

namespace mvpd_test {

#ifndef MVPD_TEST_SLOWDOWN
#error "tests/CMakeLists.txt defines MVPD_TEST_SLOWDOWN for every test (mvpd_test_support)"
#endif
inline constexpr int kSlowdown = MVPD_TEST_SLOWDOWN;

}  // namespace mvpd_test
