pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)

# mvpd::service — daemon building blocks: systemd notification, signals, health statistics.
add_library(mvpd_service src/notify.cpp src/signals.cpp src/latency.cpp src/allocator.cpp src/health.cpp)
add_library(mvpd::service ALIAS mvpd_service)
target_include_directories(mvpd_service PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mvpd_service PUBLIC mvpd::base PRIVATE PkgConfig::SYSTEMD Threads::Threads)
target_compile_options(mvpd_service PRIVATE -Wall -Wextra)

# The daemon: wires capture, inference and transport (the only place that knows all three).
if(TARGET mvpd::capture AND TARGET mvpd::inference AND TARGET mvpd::transport)
  find_package(OpenCV REQUIRED COMPONENTS core imgproc)
  add_library(mvpd_daemon src/daemon.cpp src/inference_worker.cpp src/check.cpp)
  add_library(mvpd::daemon ALIAS mvpd_daemon)
  target_link_libraries(mvpd_daemon PUBLIC mvpd::service mvpd::config
    PRIVATE mvpd::capture mvpd::inference mvpd::transport mvpd::calibration spdlog::spdlog
            ${OpenCV_LIBS})
  target_compile_options(mvpd_daemon PRIVATE -Wall -Wextra)

  add_executable(mvpd mvpd/main.cpp)
  target_link_libraries(mvpd PRIVATE mvpd::daemon mvpd::config mvpd::base CLI11::CLI11 spdlog::spdlog)
  target_compile_definitions(mvpd PRIVATE MVPD_VERSION="${PROJECT_VERSION}")
  install(TARGETS mvpd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

# mvpctl: the command-line tool. Each module's subcommands live in their own cmd_<module>.cpp and
# are registered in mvpctl/main.cpp.
add_executable(mvpctl
  mvpctl/main.cpp
  mvpctl/cmd_config.cpp
  mvpctl/cmd_calib.cpp)
target_link_libraries(mvpctl PRIVATE mvpd::service mvpd::config mvpd::calibration mvpd::base CLI11::CLI11
  nlohmann_json::nlohmann_json spdlog::spdlog)
target_compile_definitions(mvpctl PRIVATE MVPD_VERSION="${PROJECT_VERSION}")
target_compile_options(mvpctl PRIVATE -Wall -Wextra)
# (module sections below: each owner adds its sources and links here)
# capture: mvpctl record | replay-info | fake-gige
target_sources(mvpctl PRIVATE mvpctl/cmd_capture.cpp)
target_link_libraries(mvpctl PRIVATE mvpd::capture mvpd::capture_testing)
# transport: mvpctl echo | pub | stats
target_sources(mvpctl PRIVATE mvpctl/cmd_transport.cpp)
target_link_libraries(mvpctl PRIVATE mvpd::transport)
# inference: mvpctl infer | bench
target_sources(mvpctl PRIVATE mvpctl/cmd_infer.cpp mvpctl/cmd_bench.cpp mvpctl/cmd_model.cpp)
target_link_libraries(mvpctl PRIVATE mvpd::inference)
# evaluation: mvpctl eval
target_sources(mvpctl PRIVATE mvpctl/cmd_eval.cpp)
target_link_libraries(mvpctl PRIVATE mvpd::evaluation)
# training: mvpctl train | train plot
if(TARGET mvpd::training)
  target_sources(mvpctl PRIVATE mvpctl/cmd_train.cpp mvpctl/samples.cpp)
  # mvpctl predict: a model over a sequence with ground truth -> the file mvpctl eval reads
  target_sources(mvpctl PRIVATE mvpctl/cmd_predict.cpp)
  target_link_libraries(mvpctl PRIVATE mvpd::training)
endif()
install(TARGETS mvpctl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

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
