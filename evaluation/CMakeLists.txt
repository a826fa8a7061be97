# mvpd::evaluation — the pose-accuracy metrics of the MvP/VoxelPose papers (Panoptic AP/recall/
# MPJPE, Shelf/Campus PCP), the tracking metrics (CLEAR MOT, IDF1, jitter), the JSON input format of `mvpctl eval`, and the paper-style report.
# LibTorch-free on purpose: it depends only on mvpd::base and nlohmann_json, so evaluation builds
# and tests on machines without the network.
add_library(mvpd_evaluation
  src/breakdown.cpp
  src/numpy_sum.cpp
  src/panoptic.cpp
  src/pcp.cpp
  src/input.cpp
  src/report.cpp
  src/tracking.cpp)
add_library(mvpd::evaluation ALIAS mvpd_evaluation)
target_include_directories(mvpd_evaluation PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(mvpd_evaluation PUBLIC mvpd::base nlohmann_json::nlohmann_json PRIVATE mvpd::base_json)
target_compile_options(mvpd_evaluation PRIVATE -Wall -Wextra)
# The metrics must round exactly like numpy does: no fused multiply-add contraction, no fast-math.
target_compile_options(mvpd_evaluation PRIVATE -ffp-contract=off -fno-fast-math)
