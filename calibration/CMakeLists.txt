# mvpd::calibration — camera model, projection, importers (Panoptic, Shelf/Campus, OpenCV) and the
# rig-YAML camera writer. Depends only on mvpd::base, mvpd::base_yaml, yaml-cpp and nlohmann_json.
add_library(mvpd_calibration
  src/camera.cpp
  src/import.cpp
  src/yaml_io.cpp
  src/board.cpp)
add_library(mvpd::calibration ALIAS mvpd_calibration)
target_include_directories(mvpd_calibration PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(mvpd_calibration PUBLIC mvpd::base mvpd::base_yaml yaml-cpp PRIVATE mvpd::base_json)
target_compile_options(mvpd_calibration PRIVATE -Wall -Wextra)
add_subdirectory(solve)
