# The Python module's tests: pytest (Debian's python3-pytest) on Debian's python3 with the build
# tree's package first on PYTHONPATH, real `mvpctl pub`/`record`/`track` children, loopback DDS in
# scripts/test.sh's private namespace. One ctest entry per test file.
if(NOT TARGET mvpd_python)
  return()  # sanitizer trees, or MVPD_BUILD_PYTHON off (python/CMakeLists.txt)
endif()
foreach(name subscriber files doc_example)
  add_test(NAME python.${name}
    COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
            ${CMAKE_CURRENT_SOURCE_DIR}/test_${name}.py
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  mvpd_timeout(limit 300)
  set_tests_properties(python.${name} PROPERTIES
    TIMEOUT ${limit}
    LABELS python
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;MVPCTL=$<TARGET_FILE:mvpctl>;MVPD_SHARED_DIR=${MVPD_SHARED_DIR};MVPD_SOURCE_DIR=${PROJECT_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1")
endforeach()

# `cmake --install --component python` into a temporary prefix; the package imported from there.
add_test(NAME python.install
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${PROJECT_BINARY_DIR}
          ${Python3_EXECUTABLE} ${MVPD_PYTHON_INSTALL_DIR})
mvpd_timeout(limit 120)
set_tests_properties(python.install PROPERTIES TIMEOUT ${limit} LABELS python)
