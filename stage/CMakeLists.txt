# mvpd::stage — the frame stage: what the daemon's inference worker and `mvpctl predict` both do
# with a frame set's views (a rig's pipeline and describer built the one way, setup.hpp).
add_library(mvpd_stage INTERFACE)
add_library(mvpd::stage ALIAS mvpd_stage)
target_include_directories(mvpd_stage INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mvpd_stage INTERFACE mvpd::inference mvpd::appearance mvpd::tracking
  mvpd::config mvpd::base)
