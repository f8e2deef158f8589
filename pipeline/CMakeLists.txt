bisector_folder_library(pipeline bisector::core Qhull::qhull_r assimp::assimp)
# nanoflann is header-only and only .cpp files include it.
target_include_directories(bisector_pipeline PRIVATE ${NANOFLANN_INCLUDE_DIR})
