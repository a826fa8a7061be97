# Inference tests: one GoogleTest binary (checkpoint reader, config reader, network parity
# against the r18-3view reference fixture, preprocessing, the LibTorch error classifier, the
# heatmap refinement and duplicate suppression after the network) plus an end-to-end run of
# `mvpctl infer --raw` on the fixture checked by a small script.
add_executable(inference_tests
  fixture.cpp
  checkpoint_test.cpp
  checkpoint_integrity_test.cpp
  checkpoint_index_test.cpp
  config_test.cpp
  cpu_arena_test.cpp
  init_test.cpp
  model_text_test.cpp
  parity_test.cpp
  peak_triangulation_test.cpp
  preprocess_test.cpp
  torch_error_test.cpp)
target_link_libraries(inference_tests PRIVATE mvpd::inference mvpd::inference_core
  mvpd_test_support opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json)
mvpd_test_paths(inference_tests)
target_compile_options(inference_tests PRIVATE -Wall -Wextra -Wno-unused-parameter)
# One ctest per suite (not per test): the parity suite shares one forward pass inside its process,
# and every process start loads LibTorch, so per-test processes would triple the suite's time.
# ResourceExhausted lowers the process's address-space limit: it must run alone in its process.
foreach(suite PeakTriangulation DuplicateSuppression Checkpoint CheckpointIntegrity Initialisation InitialisationVariants CheckpointIndex Cases/MalformedArchive OfficialConfig Cases/OfficialConfigErrors ModelText
              Cases/ModelTextErrors Parity Cases/RayconvOrders
              Preprocess Cases/WarpMatchesOpenCv TorchError ResourceExhausted)
  string(REPLACE "Cases/" "" name ${suite})
  add_test(NAME inference.${name} COMMAND inference_tests --gtest_filter=${suite}.*)
  set_tests_properties(inference.${name} PROPERTIES LABELS inference)
endforeach()
# Under ASan the allocator is ASan's, which by default aborts on a failed allocation instead of
# returning null as glibc's malloc does; the test is about LibTorch's and our reaction to that
# null, so it asks ASan for the glibc behaviour.
if(MVPD_SANITIZE STREQUAL "address")
  set_tests_properties(inference.ResourceExhausted PROPERTIES
    ENVIRONMENT "ASAN_OPTIONS=allocator_may_return_null=1")
elseif(MVPD_SANITIZE STREQUAL "thread")
  # TSan's allocator likewise; appended, so that scripts/test.sh's suppressions stay in force.
  set_tests_properties(inference.ResourceExhausted PROPERTIES
    ENVIRONMENT_MODIFICATION "TSAN_OPTIONS=string_append::allocator_may_return_null=1")
endif()

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/check_infer.py)
add_test(NAME inference.mvpctl_infer_end_to_end
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_infer.py
          $<TARGET_FILE:mvpctl> ${MVPD_SHARED_DIR}/fixtures/mvp/r18-3view ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(inference.mvpctl_infer_end_to_end PROPERTIES LABELS inference SKIP_RETURN_CODE 77)
endif()

# The GPU check's CPU part (scripts/device-check.sh): prepares the device inputs with this build's
# mvpd-infer-check, configures and builds the inference-only configuration (LibTorch alone) in
# a folder of its own, and runs the CPU parity against the fixture. Slow (a second build of the
# core on a cold cache): label device_check to exclude it with -LE device_check.
add_test(NAME inference.device_check_cpu
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/device_check_test.sh ${CMAKE_BINARY_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/device-check ${MVPD_SHARED_DIR}/fixtures/mvp/r18-3view)
mvpd_timeout(limit 900)
set_tests_properties(inference.device_check_cpu PROPERTIES LABELS "inference;device_check"
  SKIP_RETURN_CODE 77 TIMEOUT ${limit})
