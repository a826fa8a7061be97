# mvpctl/: the command family and mvpd::cli (tests/mvpctl mirrors the module).
# mvpd::cli (exit statuses, load_rig_or_report, stop token and signals, percentile, atomic
# output): unit tests, no child processes. Each test blocks signals in its own process.
add_executable(mvpctl_cli_tests cli_test.cpp)
target_link_libraries(mvpctl_cli_tests PRIVATE mvpd::cli mvpd_test_support)
mvpd_timeout(limit 60)
gtest_discover_tests(mvpctl_cli_tests TEST_PREFIX "mvpctl." DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${limit})

# mvpctl and its two helpers behind one name (help, dispatch, exit statuses, signals, ldd).
if(TARGET mvpctl-capture AND TARGET mvpctl-model)
  add_executable(mvpctl_tests mvpctl_test.cpp)
  target_include_directories(mvpctl_tests PRIVATE ${PROJECT_SOURCE_DIR}/mvpctl)
  target_link_libraries(mvpctl_tests PRIVATE mvpd::cli mvpd_test_support)
  mvpd_test_paths(mvpctl_tests)
  get_property(mvpd_have_fake_gige GLOBAL PROPERTY MVPD_CAPTURE_HAVE_GIGE)
  if(mvpd_have_fake_gige)
    target_compile_definitions(mvpctl_tests PRIVATE MVPD_HAVE_FAKE_GIGE=1)
  endif()
  add_dependencies(mvpctl_tests mvpctl mvpctl-capture mvpctl-model)
  mvpd_timeout(limit 120)
  gtest_discover_tests(mvpctl_tests TEST_PREFIX "mvpctl." DISCOVERY_TIMEOUT 60
                       PROPERTIES TIMEOUT ${limit})
endif()

# mvpctl predict (synthetic scenes and recordings -> the frames file mvpctl eval reads), on the
# tiny training model: a few seconds each.
if(TARGET mvpd::training AND TARGET mvpd::capture)
  # RecordingSamples / SyntheticSamples live in mvpctl's sources: compiled in to test them directly.
  add_executable(mvpctl_predict_tests predict_test.cpp ${PROJECT_SOURCE_DIR}/mvpctl/samples.cpp)
  target_include_directories(mvpctl_predict_tests PRIVATE ${PROJECT_SOURCE_DIR}/mvpctl)
  target_link_libraries(mvpctl_predict_tests PRIVATE mvpd::capture mvpd::config mvpd::training
    mvpd_test_support nlohmann_json::nlohmann_json opencv_imgproc)
  mvpd_test_paths(mvpctl_predict_tests)
  add_dependencies(mvpctl_predict_tests mvpctl mvpctl-model)
  mvpd_timeout(limit 120)
  gtest_discover_tests(mvpctl_predict_tests TEST_PREFIX "mvpctl." DISCOVERY_TIMEOUT 60
                       PROPERTIES TIMEOUT ${limit})
endif()

