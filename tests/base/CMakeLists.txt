# Base tests: the shared assignment solver (hand-solved cases, brute force, workspace reuse) and
# the input hygiene every file read goes through (devices, FIFOs, directories, size limits).
add_executable(base_tests assignment_test.cpp input_file_test.cpp median_test.cpp)
target_link_libraries(base_tests PRIVATE mvpd::base mvpd_test_support)
target_compile_options(base_tests PRIVATE -Wall -Wextra)
gtest_discover_tests(base_tests TEST_PREFIX "base." DISCOVERY_TIMEOUT 60 PROPERTIES LABELS base)
