# mvpd::http — the read-only HTTP server (GET routes, static files from one folder, Server-Sent
# Events) on civetweb, and the Prometheus text exposition (metrics.hpp). Depends on base only:
# the daemon (service/) and the viewer feed it.
#
# Debian 12's libcivetweb-dev ships a CMake package whose targets file also imports the civetweb
# server binary (package `civetweb`, not installed) and fails when it is missing, and no
# pkg-config file: the library and header are found directly.
find_path(CIVETWEB_INCLUDE_DIR civetweb.h REQUIRED)
find_library(CIVETWEB_LIBRARY civetweb REQUIRED)
if(NOT TARGET civetweb::civetweb)
  add_library(civetweb::civetweb UNKNOWN IMPORTED GLOBAL)
  set_target_properties(civetweb::civetweb PROPERTIES
    IMPORTED_LOCATION "${CIVETWEB_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${CIVETWEB_INCLUDE_DIR}"
    INTERFACE_COMPILE_DEFINITIONS "CIVETWEB_DLL_IMPORTS")
endif()

add_library(mvpd_http src/server.cpp src/static_files.cpp src/metrics.cpp)
add_library(mvpd::http ALIAS mvpd_http)
target_include_directories(mvpd_http PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mvpd_http PUBLIC mvpd::base PRIVATE civetweb::civetweb Threads::Threads ${CMAKE_DL_LIBS})
target_compile_options(mvpd_http PRIVATE -Wall -Wextra)
