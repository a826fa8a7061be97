# mvpd::appearance — per-person colour descriptors sampled from the camera images at a 3D pose's
# projected bones, with occlusion by the other persons taken into account. The tracker's
# appearance cue (docs/tracking.md): service/ computes them between inference and tracking.
# Depends on base and calibration (the camera model) and OpenCV core (the images); no LibTorch.
find_package(OpenCV REQUIRED COMPONENTS core)
add_library(mvpd_appearance src/describer.cpp)
add_library(mvpd::appearance ALIAS mvpd_appearance)
target_include_directories(mvpd_appearance PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(mvpd_appearance PUBLIC mvpd::base mvpd::calibration ${OpenCV_LIBS})
target_include_directories(mvpd_appearance SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_compile_options(mvpd_appearance PRIVATE -Wall -Wextra)

if(MVPD_BUILD_BENCHMARKS)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_executable(appearance_bench bench/describer_bench.cpp)
    target_link_libraries(appearance_bench PRIVATE mvpd::appearance benchmark::benchmark)
    # The allocation counter the tracker's benchmark uses too.
    target_include_directories(appearance_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  endif()
endif()
