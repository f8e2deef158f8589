file(GLOB app_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(bisector ${app_srcs})
target_link_libraries(bisector PRIVATE bisector::recognizer bisector::synth bisector::monitor CLI11::CLI11
                      bisector_options)
# CLI11 and toml++ are header-only and every command includes them: parse them once.
target_precompile_headers(bisector PRIVATE <CLI/CLI.hpp> <toml++/toml.h> <Eigen/Core> <iostream>
                          <string> <vector> <bisector/recognizer/database.h>)
