# The monitor: message schema, the Beast HTTP/WebSocket server (server.cpp only includes
# Beast), the live sink, the viewer's and review's back ends.
bisector_folder_library(monitor bisector::live nlohmann_json::nlohmann_json)
target_link_libraries(bisector_monitor PRIVATE Boost::headers spdlog::spdlog)
# The page's assets in this build tree (web/CMakeLists.txt); an installed binary never reads them.
target_compile_definitions(bisector_monitor PRIVATE BISECTOR_WEB_BUILD_DIR="${CMAKE_BINARY_DIR}/web/dist"
                                                    BISECTOR_BUILD_DIR="${CMAKE_BINARY_DIR}")
