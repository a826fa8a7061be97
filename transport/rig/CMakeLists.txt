# mvpd::transport_rig — the rig's transport section as transport::Options (header-only). Not part
# of mvpd::transport: the installed client library knows nothing of the rig schema.
add_library(mvpd_transport_rig INTERFACE)
add_library(mvpd::transport_rig ALIAS mvpd_transport_rig)
target_include_directories(mvpd_transport_rig INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mvpd_transport_rig INTERFACE mvpd::transport mvpd::config)
