# mvpd::inference_core — the MvP network, checkpoint reader/writer and tensor-op preprocessing:
# every header of mvpd/inference/core/ may include ATen. Depends on LibTorch, the header-only part
# of mvpd::base and the torch-free mvpd::inference_model only, so it also builds stand-alone on a
# GPU machine that has nothing but a (CUDA) LibTorch and a compiler:
#   cmake -S inference/core -B build-core -DCMAKE_PREFIX_PATH=/path/to/libtorch && cmake --build build-core
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  cmake_minimum_required(VERSION 3.18)
  project(mvpd_inference_core LANGUAGES CXX)
  set(CMAKE_CXX_STANDARD 17)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
  if(NOT CMAKE_BUILD_TYPE)
    set(CMAKE_BUILD_TYPE Release)
  endif()
  find_package(Torch REQUIRED)
  set(MVPD_CORE_STANDALONE ON)
endif()
# Stand-alone: this project alone, or the top-level MVPD_INFERENCE_ONLY configuration
# (inference/standalone), which sets MVPD_CORE_STANDALONE before adding this directory.
if(MVPD_CORE_STANDALONE)
  add_library(mvpd_base_headers INTERFACE)
  add_library(mvpd::base_headers ALIAS mvpd_base_headers)
  target_include_directories(mvpd_base_headers INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/../../base/include)
  add_subdirectory(../model ${CMAKE_CURRENT_BINARY_DIR}/model)
endif()

add_library(mvpd_inference_core STATIC
  src/checkpoint.cpp
  src/checkpoint_writer.cpp
  src/cpu_arena.cpp
  src/network.cpp
  src/preprocess.cpp
  src/torch_error.cpp)
add_library(mvpd::inference_core ALIAS mvpd_inference_core)
target_include_directories(mvpd_inference_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(mvpd_inference_core PUBLIC ${TORCH_LIBRARIES} mvpd::base_headers
  mvpd_inference_model)
# The checkpoint writer replaces its file with base's replace_file_atomically(). Standalone (GPU
# machine: no spdlog) that one source file of base is compiled in; it needs nothing but libc.
if(MVPD_CORE_STANDALONE)
  target_sources(mvpd_inference_core PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../../base/src/atomic_file.cpp)
else()
  target_link_libraries(mvpd_inference_core PRIVATE mvpd::base)
endif()
target_compile_options(mvpd_inference_core PRIVATE -Wall -Wextra -Wno-unused-parameter)
# The decoder's fused CPU loops (network.cpp) run under at::parallel_for, which is a serial loop
# unless the translation unit is compiled with OpenMP (libgomp, which Debian's LibTorch uses
# too). Not in the stand-alone build: it links LibTorch alone (a wheel's LibTorch carries its own
# copy of libgomp, and its GPU path does not use these loops).
if(NOT MVPD_CORE_STANDALONE)
  find_package(OpenMP REQUIRED COMPONENTS CXX)
  target_link_libraries(mvpd_inference_core PRIVATE OpenMP::OpenMP_CXX)
endif()
