add_subdirectory(options)

# mvpd::capture — camera sources (V4L2, GigE Vision via Aravis, synthetic, replay), frame-set
# synchronization, the ring buffer to the consumer, recording. Knows nothing of inference or DDS.
# aruco (Debian's libopencv-contrib-dev) draws the ChArUco board of the synthetic charuco scene.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d aruco)
find_package(JPEG REQUIRED)
find_package(ZLIB REQUIRED)  # crc32 of recorded frames
pkg_check_modules(ARAVIS IMPORTED_TARGET aravis-0.8)

add_library(mvpd_capture
  src/frame.cpp
  src/ring.cpp
  src/synchronizer.cpp
  src/source.cpp
  src/jpeg.cpp
  src/v4l2.cpp
  src/synthetic.cpp
  src/synthetic_charuco.cpp
  src/recording.cpp
  src/replay.cpp
  src/pipeline.cpp
  src/ground_truth.cpp)
add_library(mvpd::capture ALIAS mvpd_capture)
target_include_directories(mvpd_capture PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(mvpd_capture
  PUBLIC mvpd::base mvpd::capture_options mvpd::calibration Threads::Threads
  PRIVATE ${OpenCV_LIBS} JPEG::JPEG ZLIB::ZLIB mvpd::base_json spdlog::spdlog)
target_include_directories(mvpd_capture PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_options(mvpd_capture PRIVATE -Wall -Wextra)

if(ARAVIS_FOUND AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/gige.cpp)
  target_sources(mvpd_capture PRIVATE src/gige.cpp src/glib_error.cpp)
  target_link_libraries(mvpd_capture PUBLIC PkgConfig::ARAVIS)
  target_compile_definitions(mvpd_capture PUBLIC MVPD_CAPTURE_HAVE_GIGE=1)
  set_property(GLOBAL PROPERTY MVPD_CAPTURE_HAVE_GIGE ON)
else()
  message(STATUS "capture: aravis-0.8 not found (needs libaravis-dev and libusb-1.0-0-dev): no GigE source")
endif()

# Test doubles (the in-process V4L2 device, Aravis's GigE Vision fake camera): for tests,
# benchmarks and `mvpctl fake-gige`, never linked into the production capture library.
add_subdirectory(testing)

if(MVPD_BUILD_BENCHMARKS)
  find_package(benchmark QUIET)
  if(benchmark_FOUND AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/capture_bench.cpp)
    add_executable(capture_bench bench/capture_bench.cpp)
    target_link_libraries(capture_bench PRIVATE mvpd::capture benchmark::benchmark ${OpenCV_LIBS})
  endif()
endif()
