# Transport tests: real Cyclone DDS, publisher and subscriber in separate processes (this test
# binary and mvpctl children), loopback only. Run inside scripts/test.sh's network namespace.
find_package(CycloneDDS REQUIRED)  # dds.h for dds_error_test
add_executable(transport_tests
  transport_unit_test.cpp
  transport_process_test.cpp
  transport_cli_test.cpp
  dds_error_test.cpp
  writer_identity_test.cpp
  frames_test.cpp)
# dds_error_test reaches the module's private classify_dds (transport/src), hence dds.h; the unit
# test converts and writes hand-made wire samples (from_wire, the idlc-generated mvpd_msgs.h).
target_include_directories(transport_tests PRIVATE ${PROJECT_SOURCE_DIR}/transport/src
  ${PROJECT_BINARY_DIR}/transport/idl)
target_link_libraries(transport_tests PRIVATE mvpd::transport mvpd_test_support
  nlohmann_json::nlohmann_json CycloneDDS::ddsc)
mvpd_test_paths(transport_tests)
add_dependencies(transport_tests mvpctl)
# ThreadSanitizer suppressions: one file for the whole suite (tests/tsan.supp), set by
# scripts/test.sh for a thread-sanitized tree.
mvpd_timeout(limit 90)
gtest_discover_tests(transport_tests TEST_PREFIX "transport."
  PROPERTIES TIMEOUT ${limit} LABELS transport)

# The installed client package: install this build to a temporary prefix and build the example
# subscriber against it with find_package(mvpd).
add_test(NAME transport.install.ExampleBuildsAgainstInstalledPackage
  COMMAND ${CMAKE_COMMAND}
    -DBUILD_DIR=${PROJECT_BINARY_DIR}
    -DEXAMPLE_DIR=${PROJECT_SOURCE_DIR}/transport/examples/pose_client
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_test
    -DGENERATOR=${CMAKE_GENERATOR}
    -DMVPCTL=$<TARGET_FILE:mvpctl>
    -P ${CMAKE_CURRENT_SOURCE_DIR}/install_test.cmake)
mvpd_timeout(limit 240)
set_tests_properties(transport.install.ExampleBuildsAgainstInstalledPackage PROPERTIES
  TIMEOUT ${limit} LABELS transport)
