# mvpd::http — the read-only HTTP server (GET/HEAD routes, static files from one folder,
# Server-Sent Events) on Boost.Beast and Boost.Asio, and the Prometheus text exposition
# (metrics.hpp). Depends on base only: the daemon (service/) and the viewer feed it.
#
# Beast and Asio are header-only in Debian's Boost 1.74 (Boost.System too, since 1.69); only
# server.cpp includes them, so their compile cost stays in this one translation unit.
find_package(Boost 1.74 REQUIRED)

add_library(mvpd_http src/server.cpp src/static_files.cpp src/metrics.cpp)
add_library(mvpd::http ALIAS mvpd_http)
target_include_directories(mvpd_http PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mvpd_http PUBLIC mvpd::base PRIVATE Boost::headers Threads::Threads)
# Beast speaks std::string_view; no deprecated Asio interfaces.
target_compile_definitions(mvpd_http PRIVATE BOOST_ASIO_NO_DEPRECATED BOOST_BEAST_USE_STD_STRING_VIEW)
target_compile_options(mvpd_http PRIVATE -Wall -Wextra)
