# mvpd::inference_model — the torch-free description of an MvP model: ModelConfig (architecture
# hyper-parameters and the state-dict layout), the camera/view geometry MvP consumes, and the
# reader of the authors' model-config YAML. Nothing here includes ATen, so torch-free tools
# (mvpctl config check) validate model configs with the very reader inference uses.
# Headers under mvpd/inference/model/ never include LibTorch; headers under
# mvpd/inference/core/ do.
add_library(mvpd_inference_model STATIC src/model_config.cpp src/model_text.cpp src/view_geometry.cpp
  src/checkpoint_index.cpp)
add_library(mvpd::inference_model ALIAS mvpd_inference_model)
target_include_directories(mvpd_inference_model PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
# The stand-alone core build has no inference/CMakeLists.txt to add options/ (its file bounds).
if(NOT TARGET mvpd::inference_options)
  add_subdirectory(../options ${CMAKE_CURRENT_BINARY_DIR}/options)
endif()
target_link_libraries(mvpd_inference_model PUBLIC mvpd::base_headers mvpd::inference_options)
target_compile_options(mvpd_inference_model PRIVATE -Wall -Wextra -Wno-unused-parameter)
# The checkpoint index (checkpoint_index.cpp) is the one reader of a torch.save archive's
# structure and its data.pkl, for inference/core's loader and for torch-free verification
# (mvpctl config check). libzip reads the archive and checks every member's CRC-32: required in
# the full tree; a stand-alone GPU build without it checks only the file and its header, and the
# core reads data.pkl through PyTorchStreamReader (verify the checkpoint on the host with
# `mvpctl model verify`).
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  if(MVPD_CORE_STANDALONE)
    pkg_check_modules(MVPD_MODEL_LIBZIP IMPORTED_TARGET libzip)
  else()
    pkg_check_modules(MVPD_MODEL_LIBZIP REQUIRED IMPORTED_TARGET libzip)
  endif()
endif()
if(MVPD_MODEL_LIBZIP_FOUND)
  target_link_libraries(mvpd_inference_model PRIVATE PkgConfig::MVPD_MODEL_LIBZIP)
  target_compile_definitions(mvpd_inference_model PRIVATE MVPD_HAVE_LIBZIP=1)
else()
  message(WARNING "libzip not found: checkpoints are loaded without CRC-32 verification")
endif()
if(MVPD_CORE_STANDALONE)
  # Input hygiene for the checkpoint path (base/input_file.cpp: libc only); in the full tree it
  # comes with mvpd::base.
  target_sources(mvpd_inference_model PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../../base/src/input_file.cpp)
else()
  # The official-config reader needs yaml-cpp and base's diagnostics: part of the full tree only,
  # not of the stand-alone core build on a GPU machine.
  target_sources(mvpd_inference_model PRIVATE src/official_config.cpp)
  target_link_libraries(mvpd_inference_model PUBLIC mvpd::base PRIVATE yaml-cpp)
endif()
