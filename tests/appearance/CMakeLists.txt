# Appearance tests: the describer on the synthetic renderer's people (distinct people apart, one
# person steady), occlusion by a nearer person, unusable input (wrong view type or size, NaN
# joints, no persons), option validation.
find_package(OpenCV REQUIRED COMPONENTS core imgproc)
add_executable(appearance_tests describer_test.cpp)
target_include_directories(appearance_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../capture)
target_link_libraries(appearance_tests PRIVATE mvpd::appearance mvpd::capture mvpd_test_support
  ${OpenCV_LIBS})
target_compile_options(appearance_tests PRIVATE -Wall)
gtest_discover_tests(appearance_tests TEST_PREFIX "appearance." DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS appearance)
