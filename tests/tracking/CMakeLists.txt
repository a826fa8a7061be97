# Tracker tests: options validation, the per-joint filters, and the tracker on synthetic walking
# skeletons (crossing paths, leaving and re-entering, a camera dropping out, duplicates, gaps in
# time, empty scenes, ids, determinism, jitter and lag), plus a steady state without heap
# allocation (alloc_test.cpp replaces operator new for this binary, to count).
add_executable(tracking_tests options_test.cpp filters_test.cpp tracker_test.cpp alloc_test.cpp)
target_link_libraries(tracking_tests PRIVATE mvpd::tracking mvpd_test_support)
target_compile_options(tracking_tests PRIVATE -Wall -Wextra)
gtest_discover_tests(tracking_tests TEST_PREFIX "tracking." DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS tracking)
