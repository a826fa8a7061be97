# Training tests: Hungarian assignment, the authors' losses on hand-computed values, and short
# `mvpctl train` runs on a tiny model (loss falls, resume reproduces, checkpoint loads, plot).
add_executable(training_tests hungarian_test.cpp criterion_test.cpp run_test.cpp)
target_link_libraries(training_tests PRIVATE mvpd::training mvpd::inference mvpd::inference_core
  mvpd_test_support opencv_imgcodecs)
mvpd_test_paths(training_tests)
target_compile_options(training_tests PRIVATE -Wall -Wextra -Wno-unused-parameter)
add_dependencies(training_tests mvpctl)
gtest_discover_tests(training_tests TEST_PREFIX "training." DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS training)
