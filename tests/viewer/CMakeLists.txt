# The web viewer: mvpd::viewer's scene, messages and DDS hub (viewer_tests, real Cyclone DDS on
# loopback), and the whole viewer in a real browser (viewer.Browser.DemoWithPreviews: the demo
# daemon with previews, mvpctl view, Debian's chromium driven by playwright-core).
add_executable(viewer_tests viewer_test.cpp)
target_link_libraries(viewer_tests PRIVATE mvpd::viewer mvpd::transport mvpd::config
  mvpd::calibration mvpd_test_support nlohmann_json::nlohmann_json)
mvpd_test_paths(viewer_tests)
add_dependencies(viewer_tests mvpctl)  # the CLI test runs mvpctl view
mvpd_timeout(limit 90)
gtest_discover_tests(viewer_tests TEST_PREFIX "viewer." DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT ${limit})

find_program(MVPD_NODE node)
set(MVPD_CHROMIUM /usr/bin/chromium CACHE FILEPATH "The browser the viewer's browser test drives")
if(TARGET mvpd AND TARGET mvpctl-view AND MVPD_NODE)
  add_test(NAME viewer.Browser.DemoWithPreviews
    COMMAND ${MVPD_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/browser_test.mjs)
  mvpd_timeout(limit 420)
  set_tests_properties(viewer.Browser.DemoWithPreviews PROPERTIES
    ENVIRONMENT "MVPD_PATH=$<TARGET_FILE:mvpd>;MVPCTL_PATH=$<TARGET_FILE:mvpctl>;MVPD_SOURCE_DIR=${PROJECT_SOURCE_DIR};MVPD_ARTIFACTS=${PROJECT_BINARY_DIR}/test-artifacts;MVPD_CHROMIUM=${MVPD_CHROMIUM}"
    # The demo model on the CPU: one at a time with the other daemon tests.
    RUN_SERIAL TRUE TIMEOUT ${limit})
endif()
