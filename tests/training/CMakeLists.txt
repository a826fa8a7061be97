# Training tests: Hungarian assignment, the authors' losses on hand-computed values, and short
# `mvpctl train` runs on a tiny model (loss falls, resume reproduces, checkpoint loads, plot).
add_executable(training_tests criterion_test.cpp run_test.cpp)
# transport: its Panoptic-15 skeleton is what the trainer's left/right mirror table must match.
target_link_libraries(training_tests PRIVATE mvpd::training mvpd::inference mvpd::inference_core
  mvpd::transport mvpd_test_support opencv_imgcodecs)
mvpd_test_paths(training_tests)
target_compile_options(training_tests PRIVATE -Wall -Wextra -Wno-unused-parameter)
add_dependencies(training_tests mvpctl)
gtest_discover_tests(training_tests TEST_PREFIX "training." DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS training)

# The CMU Panoptic sample source and `mvpctl train --panoptic` on a tiny Panoptic tree the tests
# write themselves (no LibTorch headers: compiles in seconds).
add_executable(training_panoptic_tests panoptic_test.cpp)
target_link_libraries(training_panoptic_tests PRIVATE mvpd::training mvpd::calibration mvpd_test_support
  opencv_imgcodecs nlohmann_json::nlohmann_json)
mvpd_test_paths(training_panoptic_tests)
target_compile_options(training_panoptic_tests PRIVATE -Wall -Wextra -Wno-unused-parameter)
add_dependencies(training_panoptic_tests mvpctl)
gtest_discover_tests(training_panoptic_tests TEST_PREFIX "training." DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS training)
