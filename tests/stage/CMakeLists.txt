# mvpd::stage: the frame stage on the demo model (config/examples/models) with blank views.
if(TARGET mvpd::stage)
  add_executable(stage_tests frame_stage_test.cpp)
  target_link_libraries(stage_tests PRIVATE mvpd::stage mvpd::config mvpd_test_support)
  target_compile_definitions(stage_tests PRIVATE MVPD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_compile_options(stage_tests PRIVATE -Wall -Wextra)
  mvpd_timeout(limit 120)
  gtest_discover_tests(stage_tests TEST_PREFIX "stage." DISCOVERY_TIMEOUT 60
                       PROPERTIES TIMEOUT ${limit})
endif()
