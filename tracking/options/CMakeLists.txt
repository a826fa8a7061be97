# mvpd::tracking_options — the tracker's option types and their validation (TrackerOptions,
# option_problems(), validate(), panoptic15_bones()), on base only, so that config/ can parse the
# rig YAML's `tracking:` section into them without linking the tracker. mvpd::tracking links it
# publicly.
add_library(mvpd_tracking_options src/options.cpp)
add_library(mvpd::tracking_options ALIAS mvpd_tracking_options)
target_include_directories(mvpd_tracking_options PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(mvpd_tracking_options PUBLIC mvpd::base)
target_compile_options(mvpd_tracking_options PRIVATE -Wall -Wextra)
