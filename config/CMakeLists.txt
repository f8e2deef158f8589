bisector_folder_library(config Eigen3::Eigen tomlplusplus::tomlplusplus spdlog::spdlog)
target_compile_definitions(bisector_config PUBLIC BISECTOR_CONFIG_DIR="${BISECTOR_CONFIG_DIR}")
