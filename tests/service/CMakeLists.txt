if(TARGET mvpd)
  add_executable(service_tests daemon_test.cpp latency_test.cpp health_test.cpp)
  target_link_libraries(service_tests PRIVATE mvpd::service mvpd_test_support nlohmann_json::nlohmann_json)
  mvpd_test_paths(service_tests)
  target_compile_definitions(service_tests PRIVATE MVPD_PATH="$<TARGET_FILE:mvpd>")
  add_dependencies(service_tests mvpd mvpctl mvpctl-model)
  # Daemon tests run the model on the CPU: one at a time, each given a few minutes.
  mvpd_timeout(limit 300)
  gtest_discover_tests(service_tests TEST_PREFIX "service." DISCOVERY_TIMEOUT 60
                       PROPERTIES RUN_SERIAL TRUE TIMEOUT ${limit})
endif()

# The demo rig, tracked: one person per synthetic person (the tracking goal). Runs the demo
# model on the CPU for about 30 s.
if(TARGET mvpd)
  add_executable(service_demo_tracking_tests demo_tracking_test.cpp)
  target_link_libraries(service_demo_tracking_tests PRIVATE mvpd_test_support nlohmann_json::nlohmann_json)
  mvpd_test_paths(service_demo_tracking_tests)
  target_compile_definitions(service_demo_tracking_tests PRIVATE MVPD_PATH="$<TARGET_FILE:mvpd>")
  add_dependencies(service_demo_tracking_tests mvpd mvpctl)
  mvpd_timeout(limit 300)
  gtest_discover_tests(service_demo_tracking_tests TEST_PREFIX "service." DISCOVERY_TIMEOUT 60
                       PROPERTIES RUN_SERIAL TRUE TIMEOUT ${limit})
endif()

# The daemon's HTTP endpoints (/healthz, /metrics): the demo rig scraped by promtool and a real
# Prometheus server, a fake GigE camera lost and back, start errors. Runs the demo model on the
# CPU and holds the default port 9464 and the fake camera's ports: serial, with the GigE lock.
if(TARGET mvpd AND TARGET mvpd::http)
  add_executable(service_http_tests http_test.cpp)
  target_link_libraries(service_http_tests PRIVATE mvpd_test_support
    nlohmann_json::nlohmann_json)
  mvpd_test_paths(service_http_tests)
  target_compile_definitions(service_http_tests PRIVATE MVPD_PATH="$<TARGET_FILE:mvpd>")
  add_dependencies(service_http_tests mvpd mvpctl mvpctl-capture)
  mvpd_timeout(limit 400)
  gtest_discover_tests(service_http_tests TEST_PREFIX "service." DISCOVERY_TIMEOUT 60
                       PROPERTIES RUN_SERIAL TRUE TIMEOUT ${limit} RESOURCE_LOCK gige_fake_camera)
endif()

# Hostile and careless input through the real tools: devices, FIFOs, directories and corrupt files as input
# (exit 2 within a bound), checkpoint CRC-32, recording checksums, a second daemon for one rig
# (exit 1 naming the first). Daemons and DDS: serial.
if(TARGET mvpd)
  add_executable(service_reliability_tests reliability_test.cpp)
  target_link_libraries(service_reliability_tests PRIVATE mvpd_test_support nlohmann_json::nlohmann_json)
  mvpd_test_paths(service_reliability_tests)
  target_compile_definitions(service_reliability_tests PRIVATE MVPD_PATH="$<TARGET_FILE:mvpd>")
  add_dependencies(service_reliability_tests mvpd mvpctl mvpctl-model mvpctl-capture
                   mvpctl-transport)
  mvpd_timeout(limit 180)
  gtest_discover_tests(service_reliability_tests TEST_PREFIX "service." DISCOVERY_TIMEOUT 60
                       PROPERTIES RUN_SERIAL TRUE TIMEOUT ${limit})
endif()

# DdsSource, the remote camera, fed by hand through its channel (no DDS, no processes).
if(TARGET mvpd_service)
  add_executable(service_frame_link_tests frame_link_test.cpp)
  target_link_libraries(service_frame_link_tests PRIVATE mvpd::service mvpd::capture mvpd::transport
                        mvpd_test_support)
  target_include_directories(service_frame_link_tests PRIVATE ${PROJECT_SOURCE_DIR}/service/src)
  mvpd_timeout(limit 60)
  gtest_discover_tests(service_frame_link_tests TEST_PREFIX "service." DISCOVERY_TIMEOUT 60
                       PROPERTIES TIMEOUT ${limit})
endif()

# A rig split across processes: capture-role and inference-role daemons over DDS,
# compared with the single-process rig; capture node loss, recovery, clock offset; bad dds
# sources. Several daemons with the model on the CPU: serial.
if(TARGET mvpd)
  add_executable(service_frames_tests frames_test.cpp)
  target_link_libraries(service_frames_tests PRIVATE mvpd_test_support nlohmann_json::nlohmann_json)
  mvpd_test_paths(service_frames_tests)
  target_compile_definitions(service_frames_tests PRIVATE MVPD_PATH="$<TARGET_FILE:mvpd>")
  add_dependencies(service_frames_tests mvpd mvpctl mvpctl-model mvpctl-transport)
  mvpd_timeout(limit 400)
  gtest_discover_tests(service_frames_tests TEST_PREFIX "service." DISCOVERY_TIMEOUT 60
                       PROPERTIES RUN_SERIAL TRUE TIMEOUT ${limit})
endif()
