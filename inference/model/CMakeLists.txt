# mvpd::inference_model — the torch-free description of an MvP model: ModelConfig (architecture
# hyper-parameters and the state-dict layout), the camera/view geometry MvP consumes, and the
# reader of the authors' model-config YAML. Nothing here includes ATen, so torch-free tools
# (mvpctl config check) validate model configs with the very reader inference uses.
# Headers under mvpd/inference/model/ never include LibTorch; headers under
# mvpd/inference/core/ do.
add_library(mvpd_inference_model STATIC src/model_config.cpp src/model_text.cpp src/view_geometry.cpp)
add_library(mvpd::inference_model ALIAS mvpd_inference_model)
target_include_directories(mvpd_inference_model PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(mvpd_inference_model PUBLIC mvpd::base_headers)
target_compile_options(mvpd_inference_model PRIVATE -Wall -Wextra -Wno-unused-parameter)
# The official-config reader needs yaml-cpp and base's diagnostics: part of the full tree only,
# not of the stand-alone core build on a GPU machine.
if(NOT MVPD_CORE_STANDALONE)
  target_sources(mvpd_inference_model PRIVATE src/official_config.cpp)
  target_link_libraries(mvpd_inference_model PUBLIC mvpd::base PRIVATE yaml-cpp)
  # Torch-free checkpoint verification (mvpctl config check): libzip reads the archive and checks
  # every member's CRC-32. Without libzip it says it cannot (the LibTorch helper verifies then).
  target_sources(mvpd_inference_model PRIVATE src/checkpoint_index.cpp)
  find_package(PkgConfig QUIET)
  if(PkgConfig_FOUND)
    pkg_check_modules(MVPD_MODEL_LIBZIP IMPORTED_TARGET libzip)
  endif()
  if(MVPD_MODEL_LIBZIP_FOUND)
    target_link_libraries(mvpd_inference_model PRIVATE PkgConfig::MVPD_MODEL_LIBZIP)
    target_compile_definitions(mvpd_inference_model PRIVATE MVPD_HAVE_LIBZIP=1)
  endif()
endif()
