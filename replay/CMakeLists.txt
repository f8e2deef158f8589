bisector_folder_library(replay bisector::drivers)
# zlib: the session codec's compression (session_codec.cpp) only.
target_link_libraries(bisector_replay PRIVATE ZLIB::ZLIB)
