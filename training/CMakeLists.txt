# mvpd::training — MvP training with LibTorch autograd: the authors' set criterion (grouped
# Hungarian matching, focal loss, L1 on 3-D joints and their 2-D projections, auxiliary losses
# on every decoder layer), Adam with the official schedule, gradient clipping, checkpoints in the
# official format with the optimizer state beside them, resume, metrics log and plot.
# Data comes through the torch-free SampleSource interface (trainer.hpp); inference/ stays
# ignorant of capture/, so the synthetic source is wired in by mvpctl/cmd_train.cpp.
# The CMU Panoptic source (panoptic_source.cpp) reads files only and lives here.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)

add_library(mvpd_training
  src/criterion.cpp
  src/train_config.cpp
  src/trainer.cpp
  src/plot.cpp
  src/panoptic_source.cpp)
add_library(mvpd::training ALIAS mvpd_training)
target_include_directories(mvpd_training PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(mvpd_training
  PUBLIC mvpd::base mvpd::calibration mvpd::inference mvpd::inference_core mvpd::inference_model opencv_core
  PRIVATE yaml-cpp mvpd::base_json spdlog::spdlog opencv_imgproc opencv_imgcodecs)
target_compile_options(mvpd_training PRIVATE -Wall -Wextra -Wno-unused-parameter)
