# Installs BUILD_DIR's client component to a fresh prefix, builds EXAMPLE_DIR against it with find_package(mvpd),
# then runs the example against `mvpctl pub` (loopback) and checks it printed frames.
# Catches: headers or libraries missing from the install, a broken package config, the client
# library not linking or not receiving, and a dependency of the package on yaml-cpp (mvpd::base
# must need spdlog only, so a client machine needs no YAML library).
file(REMOVE_RECURSE ${WORK_DIR})
set(prefix ${WORK_DIR}/prefix)
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
endfunction()
# Only the client component: what a client machine gets, independent of the other modules.
run(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix} --component client)
run(${CMAKE_COMMAND} -S ${EXAMPLE_DIR} -B ${WORK_DIR}/example -G ${GENERATOR}
  -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${prefix})
run(${CMAKE_COMMAND} --build ${WORK_DIR}/example)

file(GLOB_RECURSE package_files ${prefix}/*.cmake)
foreach(f IN LISTS package_files)
  file(READ ${f} text)
  string(FIND "${text}" "yaml" at)
  if(NOT at EQUAL -1)
    message(FATAL_ERROR "the installed client package mentions yaml-cpp: ${f}")
  endif()
endforeach()
execute_process(COMMAND ldd ${WORK_DIR}/example/pose_client OUTPUT_VARIABLE libs)
string(FIND "${libs}" "libyaml-cpp" at)
if(NOT at EQUAL -1)
  message(FATAL_ERROR "the client example links yaml-cpp:\n${libs}")
endif()

# Receive 3 frames from a synthetic publisher on topics of its own (tests run in parallel).
string(RANDOM LENGTH 8 ALPHABET abcdefghijklmnopqrstuvwxyz suffix)
set(topic "install_test_${suffix}/poses")
execute_process(
  COMMAND sh -c "\"$0\" pub --loopback --synthetic --persons 4 --rate 50 --topic \"$1\" --skeleton-topic \"$1_skeleton\" --status-topic \"$1_status\" --quiet & p=$!; POSE_CLIENT_LOOPBACK=1 timeout 30 \"$2\" 3 0 \"$1\"; rc=$?; kill $p; wait $p; exit $rc"
          ${MVPCTL} ${topic} ${WORK_DIR}/example/pose_client
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "pose_client failed (${rc}):\n${out}\n${err}")
endif()
string(REGEX MATCHALL "seq [0-9]+: 4 persons" frames "${out}")
list(LENGTH frames n)
if(NOT n EQUAL 3)
  message(FATAL_ERROR "pose_client printed ${n} frames of 4 persons, expected 3:\n${out}")
endif()
message(STATUS "pose_client built against ${prefix} and received:\n${out}")
file(REMOVE_RECURSE ${WORK_DIR})
