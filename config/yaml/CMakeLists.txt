# mvpd::config_yaml — YamlReader: typed access to yaml-cpp nodes that records located diagnostics.
# Below mvpd::calibration (its rig-YAML camera reader uses it) and mvpd::config.
add_library(mvpd_config_yaml src/reader.cpp)
add_library(mvpd::config_yaml ALIAS mvpd_config_yaml)
target_include_directories(mvpd_config_yaml PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(mvpd_config_yaml PUBLIC mvpd::base yaml-cpp)
target_compile_options(mvpd_config_yaml PRIVATE -Wall -Wextra)
