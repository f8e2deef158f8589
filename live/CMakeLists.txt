# The streaming runner: the live pipeline's stages, its sinks, and run_online (source spec to
# recognised interactions). Above recognizer (the online recognizer, the database) and drivers.
bisector_folder_library(live bisector::recognizer bisector::drivers bisector::pipeline bisector::replay)
target_link_libraries(bisector_live PRIVATE nlohmann_json::nlohmann_json)
