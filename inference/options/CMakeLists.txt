# mvpd::inference_options — what a rig asks of inference (model files, device, precision, score
# threshold), header-only on base's headers, so that config/ can parse into it without
# linking inference.
add_library(mvpd_inference_options INTERFACE)
add_library(mvpd::inference_options ALIAS mvpd_inference_options)
target_include_directories(mvpd_inference_options INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(mvpd_inference_options INTERFACE mvpd::base_headers)
