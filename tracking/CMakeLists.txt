# mvpd::tracking — persistent person ids, duplicate suppression and joint smoothing between
# inference and transport. Depends on base only (no LibTorch, no DDS): the daemon, `mvpctl
# predict` and replay run the same code. docs/tracking.md describes it. Its options live in
# options/ (mvpd::tracking_options), which config/ parses into.
add_subdirectory(options)

add_library(mvpd_tracking src/filters.cpp src/tracker.cpp)
add_library(mvpd::tracking ALIAS mvpd_tracking)
target_include_directories(mvpd_tracking PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(mvpd_tracking PUBLIC mvpd::base mvpd::tracking_options)
target_compile_options(mvpd_tracking PRIVATE -Wall -Wextra)

if(MVPD_BUILD_BENCHMARKS)
  find_package(benchmark QUIET)
  if(benchmark_FOUND AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/tracker_bench.cpp)
    add_executable(tracking_bench bench/tracker_bench.cpp)
    target_link_libraries(tracking_bench PRIVATE mvpd::tracking benchmark::benchmark)
    # The allocation counter the tracker's allocation test uses too.
    target_include_directories(tracking_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  endif()
endif()
