# mvpd::base_json — parse_json: nlohmann_json parsing that never throws and places a syntax error
# at its line and column (the JSON counterpart of base/yaml's YamlReader). Below every module
# that reads JSON input (calibration, capture, evaluation, training); a target of its own so that
# mvpd::base, which the installed client package carries, needs nothing but spdlog.
add_library(mvpd_base_json src/reader.cpp)
add_library(mvpd::base_json ALIAS mvpd_base_json)
target_include_directories(mvpd_base_json PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(mvpd_base_json PUBLIC mvpd::base nlohmann_json::nlohmann_json)
target_compile_options(mvpd_base_json PRIVATE -Wall -Wextra)
