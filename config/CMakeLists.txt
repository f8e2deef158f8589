bisector_folder_library(config Eigen3::Eigen tomlplusplus::tomlplusplus spdlog::spdlog)
# data_dir.cpp: the source tree's config/ is used only by binaries inside this build tree.
target_compile_definitions(bisector_config PRIVATE BISECTOR_SOURCE_DATA_DIR="${BISECTOR_CONFIG_DIR}"
                                                   BISECTOR_BUILD_DIR="${CMAKE_BINARY_DIR}")
target_link_libraries(bisector_config PRIVATE ${CMAKE_DL_LIBS})
configure_file(include/bisector/version.h.in ${CMAKE_CURRENT_BINARY_DIR}/include/bisector/version.h @ONLY)
target_include_directories(bisector_config PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>)
