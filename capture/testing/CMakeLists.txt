# mvpd::capture_testing — capture's test doubles: testing::V4l2Emulator (a V4L2 device behind the
# V4l2Syscalls seam) and testing::FakeGigeCamera (Aravis's GigE Vision fake camera).
add_library(mvpd_capture_testing src/v4l2_emulator.cpp)
add_library(mvpd::capture_testing ALIAS mvpd_capture_testing)
target_include_directories(mvpd_capture_testing PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(mvpd_capture_testing PUBLIC mvpd::capture PRIVATE JPEG::JPEG)
target_compile_options(mvpd_capture_testing PRIVATE -Wall -Wextra)
if(ARAVIS_FOUND)
  target_sources(mvpd_capture_testing PRIVATE src/fake_gige_camera.cpp)
  target_link_libraries(mvpd_capture_testing PUBLIC PkgConfig::ARAVIS)
endif()
