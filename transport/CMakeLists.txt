# mvpd::transport — pose frames, skeleton and pipeline status over Cyclone DDS (C API).
# Also the installed client library: find_package(mvpd) gives mvpd::transport and mvpd::client.
find_package(CycloneDDS REQUIRED)

# options/ (mvpd::transport_options): the plain Options, which config parses the rig into.
add_subdirectory(options)

# IDL -> C with idlc. Not idlc_generate(): its INTERFACE library would make every consumer of the
# installed package compile the generated sources; here they are compiled into mvpd_transport.
set(MVPD_IDL_OUT ${CMAKE_CURRENT_BINARY_DIR}/idl)
set(MVPD_IDL ${CMAKE_CURRENT_SOURCE_DIR}/idl/mvpd_msgs.idl)
find_program(MVPD_IDLC idlc REQUIRED)  # cyclonedds-tools
add_custom_command(
  OUTPUT ${MVPD_IDL_OUT}/mvpd_msgs.c ${MVPD_IDL_OUT}/mvpd_msgs.h
  COMMAND ${CMAKE_COMMAND} -E make_directory ${MVPD_IDL_OUT}
  COMMAND ${MVPD_IDLC} -Wno-implicit-extensibility -o ${MVPD_IDL_OUT} ${MVPD_IDL}
  DEPENDS ${MVPD_IDL}
  COMMENT "idlc mvpd_msgs.idl"
  VERBATIM)

add_library(mvpd_transport
  src/types.cpp
  src/options.cpp
  src/participant.cpp
  src/dds_error.cpp
  src/convert.cpp
  src/publisher.cpp
  src/subscriber.cpp
  src/preview.cpp
  src/writer_identity.cpp
  src/frames.cpp
  src/discovery.cpp
  ${MVPD_IDL_OUT}/mvpd_msgs.c)
add_library(mvpd::transport ALIAS mvpd_transport)
set_target_properties(mvpd_transport PROPERTIES EXPORT_NAME transport OUTPUT_NAME mvpd_transport)
target_include_directories(mvpd_transport
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${MVPD_IDL_OUT} ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(mvpd_transport PUBLIC mvpd::base mvpd::transport_options Threads::Threads
  PRIVATE CycloneDDS::ddsc spdlog::spdlog)
target_compile_options(mvpd_transport PRIVATE $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra>)

# What a client application links: the subscriber API (same library; the name is the promise).
add_library(mvpd_client INTERFACE)
add_library(mvpd::client ALIAS mvpd_client)
set_target_properties(mvpd_client PROPERTIES EXPORT_NAME client)
target_link_libraries(mvpd_client INTERFACE mvpd_transport)

# Publish cost benchmark (Google Benchmark); transport/bench/bench_transport.sh runs it.
if(MVPD_BUILD_BENCHMARKS)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_executable(transport_publish_bench bench/publish_bench.cpp)
    target_link_libraries(transport_publish_bench PRIVATE mvpd::transport benchmark::benchmark)
  endif()
endif()

# ---- install / export -------------------------------------------------------------------------
# mvpd_base comes along (as mvpd::base): the transport headers use mvpd::Result.
include(CMakePackageConfigHelpers)
set(MVPD_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/mvpd)
set_target_properties(mvpd_base PROPERTIES EXPORT_NAME base)
# Instrumented static libraries (a sanitizer build) link only into programs linked with the
# sanitizer's runtime: the installed package says so (tests/transport/install_test.cmake builds
# a client against it).
if(MVPD_SANITIZE_LINK)
  target_link_options(mvpd_base INTERFACE $<INSTALL_INTERFACE:${MVPD_SANITIZE_LINK}>)
endif()
# Component "client": `cmake --install build --component client` installs just the client package.
install(TARGETS mvpd_transport mvpd_transport_options mvpd_client mvpd_base EXPORT mvpdTargets COMPONENT client
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY include/mvpd/transport DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/mvpd
  COMPONENT client)
install(DIRECTORY options/include/mvpd/transport/options
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/mvpd/transport COMPONENT client)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/base/include/mvpd/base
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/mvpd COMPONENT client)
install(FILES idl/mvpd_msgs.idl DESTINATION ${CMAKE_INSTALL_DATADIR}/mvpd/idl COMPONENT client)
install(DIRECTORY ros2/ DESTINATION ${CMAKE_INSTALL_DATADIR}/mvpd/ros2/mvpd_msgs
  COMPONENT client)
install(EXPORT mvpdTargets NAMESPACE mvpd:: DESTINATION ${MVPD_CMAKE_DIR} COMPONENT client)
configure_package_config_file(cmake/mvpdConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/mvpdConfig.cmake INSTALL_DESTINATION ${MVPD_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/mvpdConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/mvpdConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/mvpdConfigVersion.cmake DESTINATION ${MVPD_CMAKE_DIR}
  COMPONENT client)
