# mvpctl/: the command family. Users only type `mvpctl`; it is six executables (commands.hpp lists
# which subcommand lives where), so that the light one starts in milliseconds and each heavy
# dependency loads only for the commands that need it. `mvpctl` runs the others, git-style, from
# its own directory (dispatch.hpp), so all six are built into build/mvpctl/ and installed side by
# side in bindir. Each module's subcommands live in their own cmd_<module>.cpp.

# mvpd::cli — what mvpd and the mvpctl programs share (exit statuses, load_rig_or_report, the
# signal-fed stop token, percentile, atomic output, allocator and OpenMP tuning). See
# cli/CMakeLists.txt.
add_subdirectory(cli)

# mvpctl: config, calib, eval, track. It must start in a few milliseconds (docs/performance.md):
# never link LibTorch, OpenCV, Aravis, Cyclone DDS or libsystemd here (a test checks its ldd).
add_executable(mvpctl
  main.cpp
  dispatch.cpp
  cmd_config.cpp
  cmd_calib.cpp
  cmd_eval.cpp
  cmd_track.cpp
  frames_file.cpp)
target_link_libraries(mvpctl PRIVATE mvpd::cli mvpd::config mvpd::calibration mvpd::evaluation
  mvpd::inference_model mvpd::tracking mvpd::base CLI11::CLI11 nlohmann_json::nlohmann_json spdlog::spdlog)
get_property(mvpd_have_fake_gige GLOBAL PROPERTY MVPD_CAPTURE_HAVE_GIGE)
if(mvpd_have_fake_gige)
  target_compile_definitions(mvpctl PRIVATE MVPD_HAVE_FAKE_GIGE=1)  # lists mvpctl-capture's
endif()
set(mvpd_cli_programs mvpctl)

# mvpctl-transport: echo, pub, stats (Cyclone DDS, which loads OpenSSL and iceoryx at start: about
# 10 ms, half of the light mvpctl's start-up budget).
add_executable(mvpctl-transport main_transport.cpp cmd_transport.cpp)
target_link_libraries(mvpctl-transport PRIVATE mvpd::cli mvpd::transport
  mvpd::config mvpd::base CLI11::CLI11 nlohmann_json::nlohmann_json spdlog::spdlog)
list(APPEND mvpd_cli_programs mvpctl-transport)

# mvpctl-view: view (Cyclone DDS and the HTTP server; the page from viewer/web).
if(TARGET mvpd::http AND TARGET mvpd::viewer)
  add_executable(mvpctl-view main_view.cpp cmd_view.cpp)
  target_link_libraries(mvpctl-view PRIVATE mvpd::cli mvpd::viewer mvpd::http mvpd::transport
    mvpd::config mvpd::base CLI11::CLI11 nlohmann_json::nlohmann_json
    spdlog::spdlog)
  target_compile_definitions(mvpctl-view PRIVATE MVPD_VIEWER_BUILD_DIR="${MVPD_VIEWER_WEB_DIR}")
  add_dependencies(mvpctl-view mvpd_viewer_web)
  list(APPEND mvpd_cli_programs mvpctl-view)
endif()

# mvpctl-capture: record, replay-info, fake-gige (capture: OpenCV, Aravis).
if(TARGET mvpd::capture)
  add_executable(mvpctl-capture main_capture.cpp cmd_capture.cpp)
  target_link_libraries(mvpctl-capture PRIVATE mvpd::cli mvpd::capture mvpd::capture_testing mvpd::config mvpd::base
    CLI11::CLI11)
  list(APPEND mvpd_cli_programs mvpctl-capture)
endif()

# mvpctl-calib: calib board, calib solve (calibration_solve: OpenCV aruco, Ceres; capture's
# recording reader).
if(TARGET mvpd::calibration_solve AND TARGET mvpd::capture)
  add_executable(mvpctl-calib main_calib.cpp cmd_calib_solve.cpp)
  target_link_libraries(mvpctl-calib PRIVATE mvpd::cli mvpd::calibration_solve mvpd::calibration
    mvpd::capture mvpd::config mvpd::base CLI11::CLI11)
  list(APPEND mvpd_cli_programs mvpctl-calib)
endif()

# mvpctl-model: model, infer, bench, train, predict (LibTorch; the only one that tunes the
# allocator for tensors).
if(TARGET mvpd::inference)
  add_executable(mvpctl-model
    main_model.cpp
    cmd_infer.cpp
    cmd_bench.cpp
    cmd_model.cpp)
  target_link_libraries(mvpctl-model PRIVATE mvpd::cli mvpd::inference mvpd::config
    mvpd::calibration mvpd::base CLI11::CLI11 nlohmann_json::nlohmann_json spdlog::spdlog)
  # training: mvpctl train | train plot; mvpctl predict (a model over a sequence with ground
  # truth -> the file mvpctl eval reads). samples.cpp wires capture's synthetic scene and
  # recordings to training's SampleSource.
  if(TARGET mvpd::training AND TARGET mvpd::capture)
    target_sources(mvpctl-model PRIVATE cmd_train.cpp samples.cpp cmd_predict.cpp frames_file.cpp)
    target_link_libraries(mvpctl-model PRIVATE mvpd::training mvpd::capture mvpd::stage
      mvpd::tracking mvpd::appearance)
  endif()
  list(APPEND mvpd_cli_programs mvpctl-model)
endif()

foreach(program IN LISTS mvpd_cli_programs)
  target_compile_definitions(${program} PRIVATE MVPD_VERSION="${PROJECT_VERSION}")
  target_compile_options(${program} PRIVATE -Wall -Wextra)
endforeach()
# Whatever builds or runs `mvpctl` (every module's CLI tests use $<TARGET_FILE:mvpctl>) needs the
# helpers it execs beside it.
foreach(program IN LISTS mvpd_cli_programs)
  if(NOT program STREQUAL "mvpctl")
    add_dependencies(mvpctl ${program})
  endif()
endforeach()
install(TARGETS ${mvpd_cli_programs} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
