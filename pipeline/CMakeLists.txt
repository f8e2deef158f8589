bisector_folder_library(pipeline bisector::replay Qhull::qhull_r assimp::assimp PkgConfig::CAIRO)
# nanoflann is header-only and only .cpp files include it.
target_include_directories(bisector_pipeline PRIVATE ${NANOFLANN_INCLUDE_DIR})
