# The monitor's page: web/src bundled by esbuild (npm, pinned in package-lock.json, installed by
# `npm ci` from scripts/install-deps.sh) into BUILD/web/dist, which the binary serves from the
# build tree and, installed, from share/bisector/web. No network at build or run time.
find_program(BISECTOR_NODE node)
set(web_esbuild ${CMAKE_CURRENT_SOURCE_DIR}/node_modules/esbuild/package.json)
set(web_dist ${CMAKE_BINARY_DIR}/web/dist)
if(BISECTOR_NODE AND EXISTS ${web_esbuild})
  file(GLOB_RECURSE web_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*)
  add_custom_command(
    OUTPUT ${web_dist}/app.js ${web_dist}/app.js.LEGAL.txt ${web_dist}/index.html ${web_dist}/style.css
    COMMAND ${BISECTOR_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/build.mjs ${web_dist}
    DEPENDS ${web_srcs} ${CMAKE_CURRENT_SOURCE_DIR}/build.mjs ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json
    COMMENT "Bundling the monitor page (esbuild)")
  add_custom_target(bisector_web ALL DEPENDS ${web_dist}/app.js ${web_dist}/index.html ${web_dist}/style.css)
  install(DIRECTORY ${web_dist}/ DESTINATION ${CMAKE_INSTALL_DATADIR}/bisector/web COMPONENT runtime)
  set(BISECTOR_WEB_BUILT ON CACHE INTERNAL "")
else()
  message(WARNING "web/node_modules is missing (run `npm ci` in web/, scripts/install-deps.sh does): "
                  "the monitor page is not built, and --monitor / `bisector view` will say so")
  set(BISECTOR_WEB_BUILT OFF CACHE INTERNAL "")
endif()
