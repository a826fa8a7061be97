# mvpd::calibration_solve — calibrating a rig from ChArUco board views: detection (OpenCV's aruco
# module, Debian's libopencv-contrib-dev), per-camera intrinsics, initial extrinsics over a
# spanning tree of the cameras, bundle adjustment (Ceres Solver, libceres-dev), the report and its
# coverage images, the printable board (PNG; PDF through cairo when libcairo2-dev is present).
# Depends on base and calibration only; linked by mvpctl-calib, never by the light mvpctl or the
# daemon.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d aruco)
find_package(Ceres REQUIRED)
pkg_check_modules(CAIRO IMPORTED_TARGET cairo)

add_library(mvpd_calibration_solve
  src/detect.cpp
  src/solve.cpp
  src/report.cpp
  src/board_image.cpp
  src/compare.cpp)
add_library(mvpd::calibration_solve ALIAS mvpd_calibration_solve)
target_include_directories(mvpd_calibration_solve PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_include_directories(mvpd_calibration_solve PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(mvpd_calibration_solve
  PUBLIC mvpd::base mvpd::calibration
  PRIVATE ${OpenCV_LIBS} Ceres::ceres nlohmann_json::nlohmann_json)
if(CAIRO_FOUND)
  target_link_libraries(mvpd_calibration_solve PRIVATE PkgConfig::CAIRO)
  target_compile_definitions(mvpd_calibration_solve PRIVATE MVPD_HAVE_CAIRO=1)
else()
  message(STATUS "calibration_solve: cairo not found (libcairo2-dev): mvpctl calib board has no --pdf")
endif()
target_compile_options(mvpd_calibration_solve PRIVATE -Wall -Wextra)
