# mvpd::base — what every module uses: Result/Error and the exit-code table, diagnostics, logging
# (spdlog), UniqueFd, input-file hygiene (input_file.hpp), atomic file writes, the monotonic clock,
# the Panoptic-15 joint table (panoptic15.hpp). spdlog is its only dependency, so
# the installed client package (transport) needs nothing else of ours.
add_library(mvpd_base src/log.cpp src/diagnostics.cpp src/atomic_file.cpp src/assignment.cpp
  src/input_file.cpp)
add_library(mvpd::base ALIAS mvpd_base)
target_include_directories(mvpd_base PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(mvpd_base PUBLIC spdlog::spdlog)
target_compile_options(mvpd_base PRIVATE -Wall -Wextra)

# The header-only part (result.hpp, exit_code.hpp, unique_fd.hpp, clock.hpp) for targets that must
# build with nothing but a compiler and LibTorch (inference/core on a GPU machine).
add_library(mvpd_base_headers INTERFACE)
add_library(mvpd::base_headers ALIAS mvpd_base_headers)
target_include_directories(mvpd_base_headers INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
add_subdirectory(json)
add_subdirectory(yaml)
