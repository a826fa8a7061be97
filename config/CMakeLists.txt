# mvpd::base — header-mostly utilities every module uses (Result/Error, Diagnostics, logging).
add_library(mvpd_base base/src/log.cpp base/src/diagnostics.cpp base/src/yaml_util.cpp)
add_library(mvpd::base ALIAS mvpd_base)
target_include_directories(mvpd_base PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/base/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(mvpd_base PUBLIC spdlog::spdlog yaml-cpp)
target_compile_options(mvpd_base PRIVATE -Wall -Wextra)

# mvpd::config — rig YAML schema, validation, resolution.
add_library(mvpd_config src/load.cpp src/emit.cpp)
add_library(mvpd::config ALIAS mvpd_config)
target_include_directories(mvpd_config PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(mvpd_config PUBLIC mvpd::base mvpd::calibration PRIVATE yaml-cpp)
target_compile_options(mvpd_config PRIVATE -Wall -Wextra)
