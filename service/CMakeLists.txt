# mvpctl: the command-line tool. Each module's subcommands live in their own cmd_<module>.cpp and
# are registered in mvpctl/main.cpp.
add_executable(mvpctl
  mvpctl/main.cpp
  mvpctl/cmd_config.cpp
  mvpctl/cmd_calib.cpp)
target_link_libraries(mvpctl PRIVATE mvpd::config mvpd::calibration mvpd::base CLI11::CLI11
  nlohmann_json::nlohmann_json spdlog::spdlog)
target_compile_definitions(mvpctl PRIVATE MVPD_VERSION="${PROJECT_VERSION}")
target_compile_options(mvpctl PRIVATE -Wall -Wextra)
# (module sections below: each owner adds its sources and links here)
# capture: mvpctl record | replay-info | fake-gige
target_sources(mvpctl PRIVATE mvpctl/cmd_capture.cpp)
target_link_libraries(mvpctl PRIVATE mvpd::capture)
# transport: mvpctl echo | pub | stats
target_sources(mvpctl PRIVATE mvpctl/cmd_transport.cpp)
target_link_libraries(mvpctl PRIVATE mvpd::transport)
# inference: mvpctl infer | bench
target_sources(mvpctl PRIVATE mvpctl/cmd_infer.cpp mvpctl/cmd_bench.cpp)
target_link_libraries(mvpctl PRIVATE mvpd::inference)
# evaluation: mvpctl eval
target_sources(mvpctl PRIVATE mvpctl/cmd_eval.cpp)
target_link_libraries(mvpctl PRIVATE mvpd::evaluation)
install(TARGETS mvpctl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
