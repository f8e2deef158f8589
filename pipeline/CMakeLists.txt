bisector_folder_library(pipeline bisector::core)
# qhull (ibs_qhull.cpp) and assimp (object_mesh_assimp.cpp) are behind their adapters.
target_link_libraries(bisector_pipeline PRIVATE Qhull::qhull_r assimp::assimp)
# nanoflann is header-only and only .cpp files include it.
target_include_directories(bisector_pipeline PRIVATE ${NANOFLANN_INCLUDE_DIR})
