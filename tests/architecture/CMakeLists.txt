# The module map of docs/architecture.md against the configured tree (build/module-graph.tsv,
# written by the top-level CMakeLists.txt): not a module's test, the tree's.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME architecture.module_map
  COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/check_module_map.py
          ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
set_tests_properties(architecture.module_map PROPERTIES TIMEOUT 60)
