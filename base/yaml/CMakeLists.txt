# mvpd::base_yaml — YamlReader: typed access to yaml-cpp nodes that records located diagnostics.
# Every YAML parser of the project (rig, calibration, board, tracking) reports through it: the
# YAML counterpart of base/json's parse_json.
add_library(mvpd_base_yaml src/reader.cpp)
add_library(mvpd::base_yaml ALIAS mvpd_base_yaml)
target_include_directories(mvpd_base_yaml PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(mvpd_base_yaml PUBLIC mvpd::base yaml-cpp)
target_compile_options(mvpd_base_yaml PRIVATE -Wall -Wextra)
