bisector_folder_library(core Eigen3::Eigen tomlplusplus::tomlplusplus spdlog::spdlog)
# The core types (sample, rig, result, pipeline configuration, the toml++ adapter). The data they
# load by default lives in config/ (rig, pipeline, objects, bvh).
# data_dir.cpp: the source tree's config/ is used only by binaries inside this build tree.
target_compile_definitions(bisector_core PRIVATE BISECTOR_SOURCE_DATA_DIR="${BISECTOR_CONFIG_DIR}"
                                                   BISECTOR_BUILD_DIR="${CMAKE_BINARY_DIR}")
target_link_libraries(bisector_core PRIVATE ${CMAKE_DL_LIBS})
configure_file(include/bisector/version.h.in ${CMAKE_CURRENT_BINARY_DIR}/include/bisector/version.h @ONLY)
target_include_directories(bisector_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>)
