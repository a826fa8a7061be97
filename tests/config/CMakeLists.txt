add_executable(config_tests config_test.cpp diagnostics_test.cpp compare_test.cpp tracking_test.cpp
  limits_test.cpp options_table_test.cpp)
# limits_test.cpp checks the rig-name limit against transport's user-data bound.
target_link_libraries(config_tests PRIVATE mvpd::config mvpd::transport mvpd_test_support yaml-cpp)
mvpd_test_paths(config_tests)
add_dependencies(config_tests mvpctl)
# `mvpd --check` on a bad tracking section (tracking_test.cpp), where the daemon is built.
if(TARGET mvpd)
  target_compile_definitions(config_tests PRIVATE MVPD_PATH="$<TARGET_FILE:mvpd>")
  add_dependencies(config_tests mvpd)
endif()
gtest_discover_tests(config_tests TEST_PREFIX "config." DISCOVERY_TIMEOUT 60)
