# Capture tests: ring, synchronizer, V4L2 (against the in-process device emulation), synthetic,
# recording/replay (incl. a SIGKILLed mvpctl record), GigE Vision (Aravis fake cameras on
# 127.0.0.1; the suite runs in scripts/test.sh's private network namespace), stress.
find_package(OpenCV REQUIRED COMPONENTS core imgproc)
set(capture_test_sources ring_test.cpp synchronizer_test.cpp v4l2_test.cpp synthetic_test.cpp
    recording_test.cpp stress_test.cpp)
get_property(have_gige GLOBAL PROPERTY MVPD_CAPTURE_HAVE_GIGE)
if(have_gige)
  list(APPEND capture_test_sources gige_test.cpp)
endif()
add_executable(test_capture ${capture_test_sources})
target_link_libraries(test_capture PRIVATE mvpd::capture mvpd_test_support ${OpenCV_LIBS})
mvpd_test_paths(test_capture)
add_dependencies(test_capture mvpctl)
set(capture_test_env "")
if(MVPD_SANITIZE STREQUAL "thread")
  set(capture_test_env "TSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/tsan.supp")
endif()
gtest_discover_tests(test_capture TEST_PREFIX "capture." DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 120 ENVIRONMENT "${capture_test_env}")
