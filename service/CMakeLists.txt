pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)

# service/: the mvpd daemon alone, one library (mvpd::service) and the mvpd executable. The
# command family, mvpctl, and the CLI code mvpd shares with it (mvpd::cli) live in mvpctl/.
#
# mvpd::service — the daemon: it wires capture, the frame stage and transport (the only place
# that knows them all), with its systemd notification, health state and latency statistics, the
# camera previews, the frame link of split rigs and the HTTP endpoints.
if(TARGET mvpd::capture AND TARGET mvpd::inference AND TARGET mvpd::transport)
  find_package(OpenCV REQUIRED COMPONENTS core imgproc)
  pkg_check_modules(TURBOJPEG REQUIRED IMPORTED_TARGET libturbojpeg)  # camera previews
  add_library(mvpd_service src/notify.cpp src/latency.cpp src/health.cpp src/daemon.cpp
    src/inference_worker.cpp src/check.cpp src/preview.cpp src/frame_link.cpp
    src/http_endpoints.cpp)
  add_library(mvpd::service ALIAS mvpd_service)
  target_include_directories(mvpd_service PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(mvpd_service PUBLIC mvpd::base mvpd::config
    PRIVATE mvpd::capture mvpd::stage mvpd::inference mvpd::tracking mvpd::appearance mvpd::transport
            mvpd::calibration
            mvpd::http nlohmann_json::nlohmann_json spdlog::spdlog PkgConfig::TURBOJPEG
            PkgConfig::SYSTEMD Threads::Threads ${OpenCV_LIBS})
  target_compile_options(mvpd_service PRIVATE -Wall -Wextra)

  add_executable(mvpd mvpd/main.cpp)
  target_link_libraries(mvpd PRIVATE mvpd::service mvpd::cli mvpd::config mvpd::base CLI11::CLI11
    spdlog::spdlog)
  target_compile_definitions(mvpd PRIVATE MVPD_VERSION="${PROJECT_VERSION}")
  target_compile_options(mvpd PRIVATE -Wall -Wextra)
  install(TARGETS mvpd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

# Installation: mvpd above (mvpctl/ installs its programs); the systemd unit (ExecStart with the installed path), a sample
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
