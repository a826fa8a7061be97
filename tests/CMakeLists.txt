# One GoogleTest binary per module (tests/<module>/), plus end-to-end tests. Every test runs
# inside scripts/test.sh's private network namespace.
#
# mvpd_test_paths(target): compiles the fixture root, the source tree and the mvpctl binary
# into a test so it can find them however ctest is started.
function(mvpd_test_paths target)
  target_compile_definitions(${target} PRIVATE
    MVPD_SHARED_DIR="${MVPD_SHARED_DIR}"
    MVPD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    MVPD_BINARY_DIR="${PROJECT_BINARY_DIR}"
    MVPCTL_PATH="$<TARGET_FILE:mvpctl>")
endfunction()

# mvpd_timeout(var seconds): sets var to a test's time limit in this tree. Each limit is stated
# for the release build; the sanitizer trees run our code many times slower (the calibration
# solve: 6 s release, 84 s ASan+UBSan, its eight-camera case past 300 s under both), so their
# limits are MVPD_TEST_TIMEOUT_SCALE times longer. A limit catches a hang, not slowness.
# In the cache so that scripts/test.sh (its default limit) and the multi-host scripts
# (MH_SLOWDOWN) read the one factor instead of repeating it.
if(MVPD_SANITIZE)
  set(MVPD_TEST_TIMEOUT_SCALE 4 CACHE INTERNAL "test time limits' factor in this tree")
else()
  set(MVPD_TEST_TIMEOUT_SCALE 1 CACHE INTERNAL "test time limits' factor in this tree")
endif()
function(mvpd_timeout var seconds)
  math(EXPR scaled "${seconds} * ${MVPD_TEST_TIMEOUT_SCALE}")
  set(${var} ${scaled} PARENT_SCOPE)
endfunction()

add_library(mvpd_test_support INTERFACE)
target_include_directories(mvpd_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(mvpd_test_support INTERFACE GTest::gtest_main GTest::gmock)
target_compile_definitions(mvpd_test_support INTERFACE
  MVPD_TEST_SLOWDOWN=${MVPD_TEST_TIMEOUT_SCALE})

foreach(module base config calibration http capture inference tracking appearance evaluation training transport stage
               service mvpctl viewer python fuzz architecture)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
# Multi-host tests: namespaces of their own (not a module folder).
add_subdirectory(multihost)
