# mvpd::cli (exit statuses, load_rig_or_report, stop token and signals, percentile, atomic
# output): unit tests, no child processes. Each test blocks signals in its own process.
add_executable(test_cli cli_test.cpp)
target_link_libraries(test_cli PRIVATE mvpd::cli mvpd_test_support)
gtest_discover_tests(test_cli TEST_PREFIX "service." DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 60)

# mvpctl and its two helpers behind one name (help, dispatch, exit statuses, signals, ldd).
if(TARGET mvpctl-capture AND TARGET mvpctl-model)
  add_executable(test_mvpctl mvpctl_test.cpp)
  target_include_directories(test_mvpctl PRIVATE ${PROJECT_SOURCE_DIR}/service/mvpctl)
  target_link_libraries(test_mvpctl PRIVATE mvpd::cli mvpd_test_support)
  mvpd_test_paths(test_mvpctl)
  get_property(mvpd_have_fake_gige GLOBAL PROPERTY MVPD_CAPTURE_HAVE_GIGE)
  if(mvpd_have_fake_gige)
    target_compile_definitions(test_mvpctl PRIVATE MVPD_HAVE_FAKE_GIGE=1)
  endif()
  add_dependencies(test_mvpctl mvpctl mvpctl-capture mvpctl-model)
  gtest_discover_tests(test_mvpctl TEST_PREFIX "service." DISCOVERY_TIMEOUT 60
                       PROPERTIES TIMEOUT 120)
endif()

if(TARGET mvpd)
  add_executable(test_service daemon_test.cpp latency_test.cpp health_test.cpp)
  target_link_libraries(test_service PRIVATE mvpd::service mvpd_test_support nlohmann_json::nlohmann_json)
  mvpd_test_paths(test_service)
  target_compile_definitions(test_service PRIVATE MVPD_PATH="$<TARGET_FILE:mvpd>")
  add_dependencies(test_service mvpd mvpctl mvpctl-model)
  # Daemon tests run the model on the CPU: one at a time, each given a few minutes.
  gtest_discover_tests(test_service TEST_PREFIX "service." DISCOVERY_TIMEOUT 60
                       PROPERTIES RUN_SERIAL TRUE TIMEOUT 300)
endif()

# The demo rig, tracked: one person per synthetic person (issue 12's "Done when"). Runs the demo
# model on the CPU for about 30 s.
if(TARGET mvpd)
  add_executable(test_demo_tracking demo_tracking_test.cpp)
  target_link_libraries(test_demo_tracking PRIVATE mvpd_test_support nlohmann_json::nlohmann_json)
  mvpd_test_paths(test_demo_tracking)
  target_compile_definitions(test_demo_tracking PRIVATE MVPD_PATH="$<TARGET_FILE:mvpd>")
  add_dependencies(test_demo_tracking mvpd mvpctl)
  gtest_discover_tests(test_demo_tracking TEST_PREFIX "service." DISCOVERY_TIMEOUT 60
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
  add_dependencies(test_predict mvpctl mvpctl-model)
  gtest_discover_tests(test_predict TEST_PREFIX "service." DISCOVERY_TIMEOUT 60
                       PROPERTIES TIMEOUT 120)
endif()
