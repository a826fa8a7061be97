if(TARGET mvpd)
  add_executable(test_service daemon_test.cpp latency_test.cpp health_test.cpp)
  target_link_libraries(test_service PRIVATE mvpd::service mvpd_test_support nlohmann_json::nlohmann_json)
  mvpd_test_paths(test_service)
  target_compile_definitions(test_service PRIVATE MVPD_PATH="$<TARGET_FILE:mvpd>")
  add_dependencies(test_service mvpd mvpctl)
  # Daemon tests run the model on the CPU: one at a time, each given a few minutes.
  gtest_discover_tests(test_service TEST_PREFIX "service." DISCOVERY_TIMEOUT 60
                       PROPERTIES RUN_SERIAL TRUE TIMEOUT 300)
endif()

# mvpctl predict (synthetic scenes and recordings -> the frames file mvpctl eval reads), on the
# tiny training model: a few seconds each.
if(TARGET mvpd::training AND TARGET mvpd::capture)
  # RecordingSamples / SyntheticSamples live in mvpctl's sources: compiled in to test them directly.
  add_executable(test_predict predict_test.cpp ${PROJECT_SOURCE_DIR}/service/mvpctl/samples.cpp)
  target_include_directories(test_predict PRIVATE ${PROJECT_SOURCE_DIR}/service/mvpctl)
  target_link_libraries(test_predict PRIVATE mvpd::capture mvpd::config mvpd::training
    mvpd_test_support nlohmann_json::nlohmann_json opencv_imgproc)
  mvpd_test_paths(test_predict)
  add_dependencies(test_predict mvpctl)
  gtest_discover_tests(test_predict TEST_PREFIX "service." DISCOVERY_TIMEOUT 60
                       PROPERTIES TIMEOUT 120)
endif()
