add_executable(test_evaluation
  numpy_sum_test.cpp
  panoptic_test.cpp
  pcp_test.cpp
  input_test.cpp
  fixture_test.cpp
  cli_test.cpp
  worked_example_test.cpp
  tracking_test.cpp
  tracking_cli_test.cpp)
target_link_libraries(test_evaluation PRIVATE mvpd::evaluation mvpd_test_support
  nlohmann_json::nlohmann_json)
mvpd_test_paths(test_evaluation)
add_dependencies(test_evaluation mvpctl)
gtest_discover_tests(test_evaluation TEST_PREFIX "evaluation." DISCOVERY_TIMEOUT 60)
