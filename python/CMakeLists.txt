# mvpd_python — the Python package `mvpd` (pybind11, Debian's pybind11-dev and python3-numpy):
# the pose stream from the client library (mvpd::transport) and the recording and frames-file
# readers (mvpd::capture, mvpd::evaluation), as two extension modules so that `import mvpd`
# loads neither OpenCV nor the capture stack until a file is read:
#
#   mvpd/__init__.py, mvpd/_errors.py   the package (Subscriber's callback form, exceptions)
#   mvpd/_client.*.so                   Subscriber, Frame, Skeleton (links mvpd::transport)
#   mvpd/_files.*.so                    Recording, read_frames (mvpd::capture, mvpd::evaluation)
#
# Built into build/python/mvpd (PYTHONPATH=build/python), installed by `cmake --install` into
# MVPD_PYTHON_INSTALL_DIR (component `python`).
#
# The interpreter is Debian's /usr/bin/python3 (python3 on the PATH may be another one, without
# numpy); set Python3_EXECUTABLE to build for a different one.
if(EXISTS /usr/bin/python3 AND NOT DEFINED Python3_EXECUTABLE)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the mvpd module is built for")
endif()
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.6 CONFIG REQUIRED)  # pybind11-dev; uses the Python3 found above

set(MVPD_PYTHON_DIR ${CMAKE_CURRENT_BINARY_DIR}/mvpd)
# site-packages under the install prefix: with the default prefix /usr/local this is
# /usr/local/lib/python3.X/dist-packages, on Debian's sys.path.
set(MVPD_PYTHON_INSTALL_DIR
    "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages"
    CACHE STRING "Where `cmake --install` puts the mvpd package (relative: to the prefix)")

pybind11_add_module(mvpd_python_client MODULE src/client.cpp)
target_link_libraries(mvpd_python_client PRIVATE mvpd::transport)

pybind11_add_module(mvpd_python_files MODULE src/files.cpp)
target_link_libraries(mvpd_python_files PRIVATE mvpd::capture mvpd::evaluation)

foreach(target mvpd_python_client mvpd_python_files)
  string(REPLACE "mvpd_python_" "_" name ${target})
  set_target_properties(${target} PROPERTIES
    OUTPUT_NAME ${name}
    LIBRARY_OUTPUT_DIRECTORY ${MVPD_PYTHON_DIR})
  target_compile_options(${target} PRIVATE -Wall -Wextra)
endforeach()

# The pure-Python part, copied into the build tree (re-copied when it changes).
set(MVPD_PYTHON_SOURCES mvpd/__init__.py mvpd/_errors.py)
set(copied)
foreach(file ${MVPD_PYTHON_SOURCES})
  add_custom_command(
    OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/${file}
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/${file}
            ${CMAKE_CURRENT_BINARY_DIR}/${file}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${file}
    VERBATIM)
  list(APPEND copied ${CMAKE_CURRENT_BINARY_DIR}/${file})
endforeach()

# The one target to build: `--target mvpd_python`.
add_custom_target(mvpd_python ALL DEPENDS ${copied})
add_dependencies(mvpd_python mvpd_python_client mvpd_python_files)

install(TARGETS mvpd_python_client mvpd_python_files
  LIBRARY DESTINATION ${MVPD_PYTHON_INSTALL_DIR}/mvpd COMPONENT python)
install(FILES ${MVPD_PYTHON_SOURCES} DESTINATION ${MVPD_PYTHON_INSTALL_DIR}/mvpd
  COMPONENT python)
