add_executable(calibration_tests camera_test.cpp import_test.cpp)
target_link_libraries(calibration_tests PRIVATE mvpd::calibration mvpd_test_support nlohmann_json::nlohmann_json)
mvpd_test_paths(calibration_tests)
add_dependencies(calibration_tests mvpctl)
gtest_discover_tests(calibration_tests TEST_PREFIX "calibration." DISCOVERY_TIMEOUT 60)

# The calibration solver (calibration_solve) on synthetic charuco rigs rendered by capture.
if(TARGET mvpd::calibration_solve AND TARGET mvpd::capture)
  find_package(OpenCV REQUIRED COMPONENTS core imgproc aruco)
  add_executable(calibration_solve_tests solve_test.cpp unseen_rigs_test.cpp)
  target_link_libraries(calibration_solve_tests PRIVATE mvpd::calibration_solve mvpd::capture
    mvpd::config mvpd_test_support ${OpenCV_LIBS})
  target_include_directories(calibration_solve_tests PRIVATE ${OpenCV_INCLUDE_DIRS})
  mvpd_test_paths(calibration_solve_tests)
  add_dependencies(calibration_solve_tests mvpctl)
  mvpd_timeout(limit 300)
  gtest_discover_tests(calibration_solve_tests TEST_PREFIX "calibration." DISCOVERY_TIMEOUT 60
    PROPERTIES TIMEOUT ${limit})

  # mvpctl calib board | solve through the real programs (record, calib, predict).
  add_executable(calibration_cli_tests cli_test.cpp)
  target_link_libraries(calibration_cli_tests PRIVATE mvpd::calibration_solve mvpd::capture
    mvpd::config mvpd_test_support nlohmann_json::nlohmann_json ${OpenCV_LIBS})
  target_include_directories(calibration_cli_tests PRIVATE ${OpenCV_INCLUDE_DIRS})
  mvpd_test_paths(calibration_cli_tests)
  add_dependencies(calibration_cli_tests mvpctl)
  mvpd_timeout(limit 600)
  gtest_discover_tests(calibration_cli_tests TEST_PREFIX "calibration." DISCOVERY_TIMEOUT 60
    PROPERTIES TIMEOUT ${limit})
endif()
