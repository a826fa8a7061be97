add_executable(evaluation_tests
  numpy_sum_test.cpp
  panoptic_test.cpp
  pcp_test.cpp
  input_test.cpp
  fixture_test.cpp
  cli_test.cpp
  worked_example_test.cpp
  tracking_test.cpp
  tracking_cli_test.cpp
  breakdown_test.cpp)
target_link_libraries(evaluation_tests PRIVATE mvpd::evaluation mvpd_test_support
  nlohmann_json::nlohmann_json)
mvpd_test_paths(evaluation_tests)
add_dependencies(evaluation_tests mvpctl)
gtest_discover_tests(evaluation_tests TEST_PREFIX "evaluation." DISCOVERY_TIMEOUT 60)
