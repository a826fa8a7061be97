if(TARGET mvpd)
  add_executable(test_service daemon_test.cpp latency_test.cpp)
  target_link_libraries(test_service PRIVATE mvpd::service mvpd_test_support nlohmann_json::nlohmann_json)
  mvpd_test_paths(test_service)
  target_compile_definitions(test_service PRIVATE MVPD_PATH="$<TARGET_FILE:mvpd>")
  add_dependencies(test_service mvpd mvpctl)
  # Daemon tests run the model on the CPU: one at a time, each given a few minutes.
  gtest_discover_tests(test_service TEST_PREFIX "service." DISCOVERY_TIMEOUT 60
                       PROPERTIES RUN_SERIAL TRUE TIMEOUT 300)
endif()
