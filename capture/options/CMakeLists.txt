# mvpd::capture_options — what a rig asks of capture (its cameras, per-source options, sync and
# ring policy), header-only on calibration's camera type, so that config/ can parse into it
# without linking capture.
add_library(mvpd_capture_options INTERFACE)
add_library(mvpd::capture_options ALIAS mvpd_capture_options)
target_include_directories(mvpd_capture_options INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(mvpd_capture_options INTERFACE mvpd::calibration)
