pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)

# mvpd::cli — what mvpd and the mvpctl programs share (exit statuses, load_rig_or_report, the
# signal-fed stop token, percentile, atomic output). See cli/CMakeLists.txt.
add_subdirectory(cli)

# mvpd::service — daemon building blocks: systemd notification, health state and statistics,
# allocator tuning.
add_library(mvpd_service src/notify.cpp src/latency.cpp src/allocator.cpp src/health.cpp)
add_library(mvpd::service ALIAS mvpd_service)
target_include_directories(mvpd_service PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mvpd_service PUBLIC mvpd::base PRIVATE PkgConfig::SYSTEMD Threads::Threads)
target_compile_options(mvpd_service PRIVATE -Wall -Wextra)

# The daemon: wires capture, inference, tracking and transport (the only place that knows them
# all).
if(TARGET mvpd::capture AND TARGET mvpd::inference AND TARGET mvpd::transport)
  find_package(OpenCV REQUIRED COMPONENTS core imgproc)
  pkg_check_modules(TURBOJPEG REQUIRED IMPORTED_TARGET libturbojpeg)  # camera previews
  add_library(mvpd_daemon src/daemon.cpp src/inference_worker.cpp src/check.cpp src/preview.cpp src/frame_link.cpp
    src/http_endpoints.cpp)
  add_library(mvpd::daemon ALIAS mvpd_daemon)
  target_link_libraries(mvpd_daemon PUBLIC mvpd::service mvpd::config
    PRIVATE mvpd::capture mvpd::inference mvpd::tracking mvpd::appearance mvpd::transport
            mvpd::calibration
            mvpd::http nlohmann_json::nlohmann_json spdlog::spdlog PkgConfig::TURBOJPEG
            ${OpenCV_LIBS})
  target_compile_options(mvpd_daemon PRIVATE -Wall -Wextra)

  add_executable(mvpd mvpd/main.cpp)
  target_link_libraries(mvpd PRIVATE mvpd::daemon mvpd::cli mvpd::config mvpd::base CLI11::CLI11
    spdlog::spdlog)
  target_compile_definitions(mvpd PRIVATE MVPD_VERSION="${PROJECT_VERSION}")
  target_compile_options(mvpd PRIVATE -Wall -Wextra)
  install(TARGETS mvpd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

# The command-line tool is four executables (service/mvpctl/commands.hpp lists which subcommand
# lives where). Users only type `mvpctl`: it runs the other two, git-style, from its own
# directory (dispatch.hpp), so all three are built into service/ and installed side by side in
# bindir. Each module's subcommands live in their own cmd_<module>.cpp.
#
# mvpctl: config, calib, eval. It must start in a few milliseconds (docs/performance.md): never
# link LibTorch, OpenCV, Aravis, Cyclone DDS or libsystemd here (a test checks its ldd).
add_executable(mvpctl
  mvpctl/main.cpp
  mvpctl/dispatch.cpp
  mvpctl/cmd_config.cpp
  mvpctl/cmd_calib.cpp
  mvpctl/cmd_eval.cpp
  mvpctl/cmd_track.cpp)
target_link_libraries(mvpctl PRIVATE mvpd::cli mvpd::config mvpd::calibration mvpd::evaluation
  mvpd::inference_model mvpd::tracking mvpd::base CLI11::CLI11 nlohmann_json::nlohmann_json spdlog::spdlog)
get_property(mvpd_have_fake_gige GLOBAL PROPERTY MVPD_CAPTURE_HAVE_GIGE)
if(mvpd_have_fake_gige)
  target_compile_definitions(mvpctl PRIVATE MVPD_HAVE_FAKE_GIGE=1)  # lists mvpctl-capture's
endif()
set(mvpd_cli_programs mvpctl)

# mvpctl-transport: echo, pub, stats (Cyclone DDS, which loads OpenSSL and iceoryx at start: about
# 10 ms, half of the light mvpctl's start-up budget). transport_options.hpp is header-only, hence
# the include directory, not mvpd::service.
add_executable(mvpctl-transport mvpctl/main_transport.cpp mvpctl/cmd_transport.cpp)
target_include_directories(mvpctl-transport PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mvpctl-transport PRIVATE mvpd::cli mvpd::transport mvpd::config mvpd::base
  CLI11::CLI11 nlohmann_json::nlohmann_json spdlog::spdlog)
list(APPEND mvpd_cli_programs mvpctl-transport)

# mvpctl-view: view (Cyclone DDS and the HTTP server; the page from viewer/web).
if(TARGET mvpd::http AND TARGET mvpd::viewer)
  add_executable(mvpctl-view mvpctl/main_view.cpp mvpctl/cmd_view.cpp)
  target_include_directories(mvpctl-view PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(mvpctl-view PRIVATE mvpd::cli mvpd::viewer mvpd::http mvpd::transport
    mvpd::config mvpd::base CLI11::CLI11 nlohmann_json::nlohmann_json spdlog::spdlog)
  target_compile_definitions(mvpctl-view PRIVATE MVPD_VIEWER_BUILD_DIR="${MVPD_VIEWER_WEB_DIR}")
  add_dependencies(mvpctl-view mvpd_viewer_web)
  list(APPEND mvpd_cli_programs mvpctl-view)
endif()

# mvpctl-capture: record, replay-info, fake-gige (capture: OpenCV, Aravis).
if(TARGET mvpd::capture)
  add_executable(mvpctl-capture mvpctl/main_capture.cpp mvpctl/cmd_capture.cpp)
  target_link_libraries(mvpctl-capture PRIVATE mvpd::cli mvpd::capture mvpd::capture_testing mvpd::config mvpd::base
    CLI11::CLI11)
  list(APPEND mvpd_cli_programs mvpctl-capture)
endif()

# mvpctl-calib: calib board, calib solve (calibration_solve: OpenCV aruco, Ceres; capture's
# recording reader).
if(TARGET mvpd::calibration_solve AND TARGET mvpd::capture)
  add_executable(mvpctl-calib mvpctl/main_calib.cpp mvpctl/cmd_calib_solve.cpp)
  target_link_libraries(mvpctl-calib PRIVATE mvpd::cli mvpd::calibration_solve mvpd::calibration
    mvpd::capture mvpd::config mvpd::base CLI11::CLI11)
  list(APPEND mvpd_cli_programs mvpctl-calib)
endif()

# mvpctl-model: model, infer, bench, train, predict (LibTorch; the only one that tunes the
# allocator for tensors).
if(TARGET mvpd::inference)
  add_executable(mvpctl-model
    mvpctl/main_model.cpp
    mvpctl/cmd_infer.cpp
    mvpctl/cmd_bench.cpp
    mvpctl/cmd_model.cpp)
  target_link_libraries(mvpctl-model PRIVATE mvpd::cli mvpd::service mvpd::inference mvpd::config
    mvpd::calibration mvpd::base CLI11::CLI11 nlohmann_json::nlohmann_json spdlog::spdlog)
  # training: mvpctl train | train plot; mvpctl predict (a model over a sequence with ground
  # truth -> the file mvpctl eval reads). samples.cpp wires capture's synthetic scene and
  # recordings to training's SampleSource.
  if(TARGET mvpd::training AND TARGET mvpd::capture)
    target_sources(mvpctl-model PRIVATE mvpctl/cmd_train.cpp mvpctl/samples.cpp
      mvpctl/cmd_predict.cpp)
    target_link_libraries(mvpctl-model PRIVATE mvpd::training mvpd::capture mvpd::tracking
      mvpd::appearance)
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

# Installation: binaries above; the systemd unit (ExecStart with the installed path), a sample
# rig under /etc/mvpd/ (sysconfdir), the examples and the docs.
set(MVPD_EXAMPLES_DIR "${CMAKE_INSTALL_FULL_DATADIR}/mvpd/examples")
file(READ ${PROJECT_SOURCE_DIR}/systemd/mvpd.service mvpd_unit)
string(REPLACE "ExecStart=/usr/bin/env mvpd --config /etc/mvpd/rig.yaml"
  "ExecStart=${CMAKE_INSTALL_FULL_BINDIR}/mvpd --config ${CMAKE_INSTALL_FULL_SYSCONFDIR}/mvpd/rig.yaml"
  mvpd_unit "${mvpd_unit}")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/mvpd.service "${mvpd_unit}")
configure_file(${PROJECT_SOURCE_DIR}/systemd/rig.yaml.in ${CMAKE_CURRENT_BINARY_DIR}/rig.yaml @ONLY)
set(MVPD_SYSTEMD_UNIT_DIR "lib/systemd/system" CACHE STRING "Where the systemd unit is installed (relative to the prefix)")
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/mvpd.service DESTINATION ${MVPD_SYSTEMD_UNIT_DIR})
# With CMAKE_INSTALL_PREFIX=/usr, GNUInstallDirs makes this /etc/mvpd.
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/rig.yaml DESTINATION ${CMAKE_INSTALL_SYSCONFDIR}/mvpd)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/config/examples/ DESTINATION ${CMAKE_INSTALL_DATADIR}/mvpd/examples)
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR})

# The allocation counter scripts/alloc-count.sh preloads into mvpd (service/bench/alloc_count.cpp):
# a measuring tool, never linked into a product.
if(MVPD_BUILD_BENCHMARKS)
  add_library(mvpd_alloc_count MODULE bench/alloc_count.cpp)
  set_target_properties(mvpd_alloc_count PROPERTIES PREFIX "lib" OUTPUT_NAME "mvpd_alloc_count")
  target_link_libraries(mvpd_alloc_count PRIVATE ${CMAKE_DL_LIBS} Threads::Threads)
  target_compile_options(mvpd_alloc_count PRIVATE -Wall -Wextra -fno-exceptions)
endif()
