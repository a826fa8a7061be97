# Inference tests: one GoogleTest binary (checkpoint reader, config reader, network parity
# against the r18-3view reference fixture, preprocessing) plus an end-to-end run of
# `mvpctl infer --raw` on the fixture checked by a small script.
add_executable(inference_tests
  fixture.cpp
  test_checkpoint.cpp
  test_config.cpp
  test_parity.cpp
  test_preprocess.cpp)
target_link_libraries(inference_tests PRIVATE mvpd::inference mvpd::inference_core
  mvpd_test_support opencv_imgproc opencv_imgcodecs)
mvpd_test_paths(inference_tests)
target_compile_options(inference_tests PRIVATE -Wall -Wextra -Wno-unused-parameter)
gtest_discover_tests(inference_tests TEST_PREFIX "inference." DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS inference)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/check_infer.py)
add_test(NAME inference.mvpctl_infer_end_to_end
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_infer.py
          $<TARGET_FILE:mvpctl> ${MVPD_SHARED_DIR}/fixtures/mvp/r18-3view ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(inference.mvpctl_infer_end_to_end PROPERTIES LABELS inference SKIP_RETURN_CODE 77)
endif()
