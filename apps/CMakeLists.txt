file(GLOB app_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(bisector ${app_srcs})
target_link_libraries(bisector PRIVATE bisector::live bisector::synth bisector::viz bisector::monitor nlohmann_json::nlohmann_json
                                       CLI11::CLI11 bisector_options)
# CLI11 is header-only and every command includes it: parse it once.
target_precompile_headers(bisector PRIVATE <CLI/CLI.hpp> <Eigen/Core> <iostream>
                          <string> <vector> <bisector/recognizer/database.h>)
