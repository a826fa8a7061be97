# mvpd-infer-check — the MvP network without the daemon: parity of CUDA against CPU and a GPU
# benchmark (scripts/device-check.sh drives it). Needs LibTorch, mvpd::inference_core and the
# torch-free mvpd::inference_model only, so it is also the one executable of the inference-only
# configuration for GPU machines that have a PyTorch LibTorch but none of our Debian packages:
#   cmake -S . -B build-infer -G Ninja -DMVPD_INFERENCE_ONLY=ON -DCMAKE_PREFIX_PATH=<libtorch>
# In the full build it also has `prepare`, which reads the authors' YAML (yaml-cpp) and writes
# the plain-text model descriptions the inference-only build reads.
if(MVPD_INFERENCE_ONLY)
  find_package(Torch REQUIRED)
  # LibTorch states the C++ standard its headers need (2.x: 17 or 20); never build below it.
  get_target_property(mvpd_torch_std torch CXX_STANDARD)
  if(mvpd_torch_std AND mvpd_torch_std GREATER CMAKE_CXX_STANDARD)
    set(CMAKE_CXX_STANDARD ${mvpd_torch_std})
  endif()
  set(MVPD_CORE_STANDALONE ON)
  add_subdirectory(../core ${CMAKE_CURRENT_BINARY_DIR}/core)
  # The torch-free model library passes std::string into the core: it must use LibTorch's
  # libstdc++ ABI too (older PyTorch wheels use the pre-C++11 one). Targets that link torch get
  # the flag from it.
  separate_arguments(mvpd_torch_flags UNIX_COMMAND "${TORCH_CXX_FLAGS}")
  target_compile_options(mvpd_inference_model PRIVATE ${mvpd_torch_flags})
endif()

add_executable(mvpd-infer-check
  src/main.cpp
  src/args.cpp
  src/common.cpp
  src/device.cpp
  src/parity.cpp
  src/bench.cpp)
target_link_libraries(mvpd-infer-check PRIVATE mvpd::inference_core mvpd_inference_model)
target_compile_options(mvpd-infer-check PRIVATE -Wall -Wextra -Wno-unused-parameter)

# CUDA code (streams, graphs, device properties) is compiled only against a LibTorch with CUDA
# whose toolkit headers CMake found; otherwise the tool reports CUDA as absent.
if(TORCH_CUDA_LIBRARIES AND (CUDAToolkit_FOUND OR CUDA_FOUND))
  target_compile_definitions(mvpd-infer-check PRIVATE MVPD_WITH_CUDA)
  message(STATUS "mvpd-infer-check: with CUDA")
else()
  message(STATUS "mvpd-infer-check: without CUDA (this LibTorch has none, or no CUDA toolkit was found)")
endif()

if(NOT MVPD_CORE_STANDALONE)
  target_sources(mvpd-infer-check PRIVATE src/prepare.cpp)
  target_compile_definitions(mvpd-infer-check PRIVATE MVPD_INFER_CHECK_HAS_PREPARE)
  target_link_libraries(mvpd-infer-check PRIVATE mvpd::base)
endif()
