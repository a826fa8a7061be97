# mvpd::http: the server over real loopback sockets (routes, limits, static files, streams) and
# the Prometheus exposition (checked with promtool when installed).
add_executable(http_tests server_test.cpp metrics_test.cpp)
target_link_libraries(http_tests PRIVATE mvpd::http mvpd_test_support)
target_compile_options(http_tests PRIVATE -Wall -Wextra)
mvpd_timeout(limit 120)
gtest_discover_tests(http_tests TEST_PREFIX "http." DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${limit})

# The slow-client and flood attacks against /healthz (each probe answered within 100 ms). Alone
# on the machine: timing bounds and 10,000 sockets should not share it with other tests.
add_executable(http_attack_tests attack_test.cpp)
target_link_libraries(http_attack_tests PRIVATE mvpd::http mvpd_test_support)
target_compile_options(http_attack_tests PRIVATE -Wall -Wextra)
mvpd_timeout(limit 180)
gtest_discover_tests(http_attack_tests TEST_PREFIX "http." DISCOVERY_TIMEOUT 60
                     PROPERTIES RUN_SERIAL TRUE TIMEOUT ${limit})
