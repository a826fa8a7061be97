# mvpd::cli — what the mvpctl programs (mvpctl/) and the mvpd daemon share: fail() and the exit
# status of an Error (base's one table), the common main (--version, --log-level, usage errors ->
# 2), load_rig_or_report, the signal-fed stop token, percentile, whole-file output (atomic, "-" =
# stdout), and the process tuning for tensor work (allocator, OpenMP).
#
# Kept light on purpose: base, config, CLI11 and the torch-free inference_model (the model-config
# reader that checks a rig against its model) only. mvpctl starts in a few milliseconds, so
# nothing here may pull in LibTorch, OpenCV, Aravis or libsystemd.
add_library(mvpd_cli src/exit.cpp src/rig.cpp src/stop.cpp src/percentile.cpp src/output.cpp
  src/openmp.cpp src/allocator.cpp)
add_library(mvpd::cli ALIAS mvpd_cli)
target_include_directories(mvpd_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mvpd_cli PUBLIC mvpd::base mvpd::config CLI11::CLI11 Threads::Threads
  PRIVATE mvpd::inference_model)
target_compile_options(mvpd_cli PRIVATE -Wall -Wextra)
