bisector_folder_library(pipeline bisector::replay Qhull::qhull_r assimp::assimp PkgConfig::CAIRO)
target_include_directories(bisector_pipeline PUBLIC ${NANOFLANN_INCLUDE_DIR})
