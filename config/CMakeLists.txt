# mvpd::config — rig YAML schema, validation, resolution.
add_library(mvpd_config src/load.cpp src/emit.cpp src/compare.cpp src/schema.cpp
  src/options_table.cpp)
add_library(mvpd::config ALIAS mvpd_config)
target_include_directories(mvpd_config PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(mvpd_config PUBLIC mvpd::base mvpd::calibration mvpd::capture_options
  mvpd::tracking_options mvpd::transport_options
  mvpd::inference_options PRIVATE mvpd::base_yaml yaml-cpp)
target_compile_options(mvpd_config PRIVATE -Wall -Wextra)
