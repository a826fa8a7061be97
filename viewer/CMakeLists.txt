# mvpd::viewer — the live web viewer's server side without the HTTP server: the scene document
# from the rig (cameras, capture volume), the JSON messages of the stream, and the hub that
# subscribes to the pose, skeleton, status and preview topics. `mvpctl view`
# (mvpctl/cmd_view.cpp, in the mvpctl-view executable) wires it to mvpd::http.
# viewer/web/ is the page; its three.js comes from node_modules (npm ci in scripts/setup.sh) and is
# copied into the build tree at build time, so the page works offline.
add_library(mvpd_viewer src/scene.cpp src/messages.cpp src/hub.cpp)
add_library(mvpd::viewer ALIAS mvpd_viewer)
target_include_directories(mvpd_viewer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mvpd_viewer PUBLIC mvpd::base mvpd::config mvpd::transport
  PRIVATE mvpd::calibration mvpd::inference_model nlohmann_json::nlohmann_json spdlog::spdlog
)
target_compile_options(mvpd_viewer PRIVATE -Wall -Wextra)

# The page and its vendored three.js, assembled in the build tree (build/viewer/web), installed to
# share/mvpd/viewer. Missing node_modules is a configure-time error with the command that fixes it.
set(MVPD_VIEWER_NODE_MODULES ${CMAKE_CURRENT_SOURCE_DIR}/node_modules)
set(MVPD_VIEWER_WEB_DIR ${CMAKE_CURRENT_BINARY_DIR}/web CACHE INTERNAL "viewer asset folder")
if(NOT EXISTS ${MVPD_VIEWER_NODE_MODULES}/three/build/three.module.js)
  message(FATAL_ERROR "viewer: ${MVPD_VIEWER_NODE_MODULES}/three is missing; run "
                      "`npm ci --prefix ${CMAKE_CURRENT_SOURCE_DIR}` (scripts/setup.sh does)")
endif()
set(mvpd_viewer_vendor
  three/build/three.module.js
  three/build/three.core.js
  three/examples/jsm/controls/OrbitControls.js
  three/examples/jsm/renderers/CSS2DRenderer.js
  three/LICENSE)
file(GLOB mvpd_viewer_pages CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/web/*)
set(mvpd_viewer_outputs)
foreach(page IN LISTS mvpd_viewer_pages)
  get_filename_component(name ${page} NAME)
  add_custom_command(OUTPUT ${MVPD_VIEWER_WEB_DIR}/${name}
    COMMAND ${CMAKE_COMMAND} -E copy ${page} ${MVPD_VIEWER_WEB_DIR}/${name}
    DEPENDS ${page} VERBATIM)
  list(APPEND mvpd_viewer_outputs ${MVPD_VIEWER_WEB_DIR}/${name})
endforeach()
foreach(file IN LISTS mvpd_viewer_vendor)
  get_filename_component(name ${file} NAME)
  add_custom_command(OUTPUT ${MVPD_VIEWER_WEB_DIR}/vendor/${name}
    COMMAND ${CMAKE_COMMAND} -E copy ${MVPD_VIEWER_NODE_MODULES}/${file}
            ${MVPD_VIEWER_WEB_DIR}/vendor/${name}
    DEPENDS ${MVPD_VIEWER_NODE_MODULES}/${file} VERBATIM)
  list(APPEND mvpd_viewer_outputs ${MVPD_VIEWER_WEB_DIR}/vendor/${name})
endforeach()
add_custom_target(mvpd_viewer_web ALL DEPENDS ${mvpd_viewer_outputs})
install(DIRECTORY ${MVPD_VIEWER_WEB_DIR}/ DESTINATION ${CMAKE_INSTALL_DATADIR}/mvpd/viewer)
