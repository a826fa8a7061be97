# mvpd::http: the server over real loopback sockets (routes, limits, static files, streams) and
# the Prometheus exposition (checked with promtool when installed).
add_executable(http_tests server_test.cpp metrics_test.cpp)
target_link_libraries(http_tests PRIVATE mvpd::http mvpd_test_support)
target_compile_options(http_tests PRIVATE -Wall -Wextra)
mvpd_timeout(limit 120)
gtest_discover_tests(http_tests TEST_PREFIX "http." DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${limit})
