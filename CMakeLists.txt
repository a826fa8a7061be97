cmake_minimum_required(VERSION 3.22)
# C is needed by the code idlc generates for transport/.
project(mvpd VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

option(MVPD_BUILD_TESTS "Build the GoogleTest suite" ON)
option(MVPD_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
set(MVPD_SANITIZE "" CACHE STRING "Sanitizer build: '', 'address' (ASan+UBSan) or 'thread' (TSan)")

# MVPD_SANITIZE_LINK: what a program linking these libraries needs too (the installed client
# package carries it; transport/CMakeLists.txt).
if(MVPD_SANITIZE STREQUAL "address")
  set(MVPD_SANITIZE_LINK -fsanitize=address,undefined)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(${MVPD_SANITIZE_LINK})
elseif(MVPD_SANITIZE STREQUAL "thread")
  set(MVPD_SANITIZE_LINK -fsanitize=thread)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(${MVPD_SANITIZE_LINK})
elseif(NOT MVPD_SANITIZE STREQUAL "")
  message(FATAL_ERROR "MVPD_SANITIZE must be '', 'address' or 'thread', not '${MVPD_SANITIZE}'")
endif()

# libFuzzer targets (fuzz/): clang only, with MVPD_SANITIZE=address; the `fuzz` preset sets it all.
option(MVPD_FUZZ "Build the libFuzzer targets in fuzz/ (clang; see docs/reliability.md)" OFF)
if(MVPD_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

include(GNUInstallDirs)

# Fixture root: golden data made with the MvP authors' code, never copied into the repo.
set(MVPD_SHARED_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared" CACHE PATH "Location of the shared fixtures")
get_filename_component(MVPD_SHARED_DIR "${MVPD_SHARED_DIR}" ABSOLUTE)

# Inference-only configuration, for GPU machines that have a (CUDA) LibTorch, a compiler and
# CMake but none of the Debian packages below: the inference core and mvpd-infer-check only
# (inference/standalone/CMakeLists.txt; scripts/device-check.sh uses it).
option(MVPD_INFERENCE_ONLY "Build only the inference core and mvpd-infer-check (LibTorch alone)" OFF)
if(MVPD_INFERENCE_ONLY)
  add_subdirectory(inference/standalone)
  return()
endif()

find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
find_package(spdlog REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)

if(MVPD_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  enable_testing()
endif()

# Bottom layer: base/ (with base/json and base/yaml, the located JSON and YAML readers),
# calibration/ on base, config/ (the rig schema) on both.
add_subdirectory(base)
add_subdirectory(calibration)
add_subdirectory(config)
# http/ (mvpd::http): the read-only HTTP server and the Prometheus exposition; base only.
add_subdirectory(http)
# Middle layer: side by side, ignorant of each other. evaluation/ is torch-free; training/ builds
# on inference's core.
foreach(module capture inference tracking evaluation training transport appearance)
  add_subdirectory(${module})
endforeach()
# stage/ (mvpd::stage): the frame stage, a frame set's views through the model, the describer and
# the tracker; what the daemon and `mvpctl predict` share. Above inference, appearance, tracking.
if(TARGET mvpd::inference)
  add_subdirectory(stage)
endif()
# Top layer. viewer/ (the web viewer's scene, stream messages and DDS hub) sits beside service/
# (the mvpd daemon) and mvpctl/ (the command family and mvpd::cli, which builds `mvpctl view` on
# the viewer).
add_subdirectory(viewer)
add_subdirectory(service)
add_subdirectory(mvpctl)
# python/ (the `mvpd` Python package): the client library and the file readers, for Python.
# Not in sanitizer trees: an instrumented extension cannot load into Debian's python3.
option(MVPD_BUILD_PYTHON "Build the Python module mvpd (pybind11-dev)" ON)
if(MVPD_BUILD_PYTHON AND MVPD_SANITIZE STREQUAL "")
  add_subdirectory(python)
endif()

if(MVPD_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(MVPD_FUZZ)
  add_subdirectory(fuzz)
endif()

# build/module-graph.tsv: every mvpd library target with its folder and the mvpd targets it links
# (direct links, any scope), written once the whole tree is configured. tests/architecture checks
# docs/architecture.md's module map against it.
function(mvpd_write_module_graph)
  set(out "target\tfolder\tlinks\tinclude_dirs\n")
  mvpd_collect_targets(${PROJECT_SOURCE_DIR} targets)
  foreach(t IN LISTS targets)
    get_target_property(type ${t} TYPE)
    # MODULE libraries are preloaded tools (the allocation counter), not modules.
    if(NOT type MATCHES "^(STATIC|SHARED|OBJECT|INTERFACE)_LIBRARY$" OR NOT t MATCHES "^mvpd_")
      continue()
    endif()
    get_target_property(src ${t} SOURCE_DIR)
    file(RELATIVE_PATH folder ${PROJECT_SOURCE_DIR} ${src})
    set(links "")
    foreach(p LINK_LIBRARIES INTERFACE_LINK_LIBRARIES)
      get_target_property(l ${t} ${p})
      if(l)
        list(APPEND links ${l})
      endif()
    endforeach()
    set(mine "")
    foreach(l IN LISTS links)
      string(REGEX REPLACE "^\\$<LINK_ONLY:(.*)>$" "\\1" l "${l}")
      if(l MATCHES "^mvpd(::|_)")
        list(APPEND mine ${l})
      endif()
    endforeach()
    list(REMOVE_DUPLICATES mine)
    get_target_property(inc ${t} INTERFACE_INCLUDE_DIRECTORIES)
    if(NOT inc)
      set(inc "")
    endif()
    string(REGEX REPLACE "\\$<BUILD_INTERFACE:([^>]*)>" "\\1" inc "${inc}")
    string(REGEX REPLACE "\\$<INSTALL_INTERFACE:[^>]*>" "" inc "${inc}")
    string(APPEND out "${t}\t${folder}\t${mine}\t${inc}\n")
  endforeach()
  file(WRITE ${PROJECT_BINARY_DIR}/module-graph.tsv "${out}")
endfunction()
function(mvpd_collect_targets dir var)
  get_property(ts DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
  get_property(subs DIRECTORY ${dir} PROPERTY SUBDIRECTORIES)
  foreach(s IN LISTS subs)
    mvpd_collect_targets(${s} sub)
    list(APPEND ts ${sub})
  endforeach()
  set(${var} ${ts} PARENT_SCOPE)
endfunction()
cmake_language(DEFER CALL mvpd_write_module_graph)
