# mvpd::stage — the frame stage: a frame set's views through the model, the describer and the
# tracker (frame_stage.hpp), and the one way a rig's pipeline and describer are built
# (setup.hpp). The daemon's inference worker and `mvpctl predict` both run it.
add_library(mvpd_stage src/frame_stage.cpp)
add_library(mvpd::stage ALIAS mvpd_stage)
target_include_directories(mvpd_stage PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mvpd_stage PUBLIC mvpd::inference mvpd::appearance mvpd::tracking
  mvpd::config mvpd::base)
target_compile_options(mvpd_stage PRIVATE -Wall -Wextra)
