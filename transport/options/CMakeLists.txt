# mvpd::transport_options — what a program asks of transport (domain, topics, QoS, Cyclone XML),
# header-only and standard-library-only, so that config/ can parse the rig's transport section into
# it without linking transport. Installed with the client package (transport's options.hpp
# includes it).
add_library(mvpd_transport_options INTERFACE)
add_library(mvpd::transport_options ALIAS mvpd_transport_options)
set_target_properties(mvpd_transport_options PROPERTIES EXPORT_NAME transport_options)
target_include_directories(mvpd_transport_options INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
