# Capture tests: ring, synchronizer, V4L2 (against the in-process device emulation), synthetic,
# recording/replay (incl. a SIGKILLed mvpctl record), stress; and, in their own binary, GigE
# Vision against Aravis's fake cameras on 127.0.0.1 (the suite runs in scripts/test.sh's private
# network namespace). The GigE tests hold the RESOURCE_LOCK "gige_fake_camera": every fake GigE
# camera binds 127.0.0.1:3956 (GVCP), so two of them must never run at once (ctest -j).
find_package(OpenCV REQUIRED COMPONENTS core imgproc)
# No ENVIRONMENT property here: ThreadSanitizer's suppressions are one file for the whole suite
# (tests/tsan.supp), set by scripts/test.sh. (An empty ENVIRONMENT value once made
# gtest_discover_tests read the next word, RESOURCE_LOCK, as the environment, silently dropping
# the GigE tests' lock and RUN_SERIAL.)

add_executable(capture_tests ring_test.cpp synchronizer_test.cpp v4l2_test.cpp synthetic_test.cpp
  recording_test.cpp stress_test.cpp pipeline_test.cpp)
target_link_libraries(capture_tests PRIVATE mvpd::capture mvpd::capture_testing mvpd_test_support
  ${OpenCV_LIBS})
mvpd_test_paths(capture_tests)
add_dependencies(capture_tests mvpctl)
mvpd_timeout(limit 120)
gtest_discover_tests(capture_tests TEST_PREFIX "capture." DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT ${limit})

get_property(have_gige GLOBAL PROPERTY MVPD_CAPTURE_HAVE_GIGE)
if(have_gige)
  add_executable(capture_gige_tests gige_test.cpp)
  target_link_libraries(capture_gige_tests PRIVATE mvpd::capture mvpd::capture_testing
    mvpd_test_support ${OpenCV_LIBS})
  mvpd_timeout(limit 120)
  gtest_discover_tests(capture_gige_tests TEST_PREFIX "capture." DISCOVERY_TIMEOUT 60
    # The lock is for the port. The open() timeouts once blamed on a parallel training test were a
    # second fake camera on it (docs/reliability.md#the-gige-flake). RUN_SERIAL stays for another
    # reason: under CPU starvation the GV fake camera merges two software triggers into one frame
    # and trigger-index matching never pairs its frames again (PipelineFiresSoftwareTriggers...,
    # seen once in 20 runs beside busy loops); until the synchronizer resyncs, keep heavy tests
    # away from it.
    PROPERTIES TIMEOUT ${limit} RESOURCE_LOCK gige_fake_camera
    RUN_SERIAL TRUE)
endif()
