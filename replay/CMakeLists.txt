bisector_folder_library(replay bisector::drivers ZLIB::ZLIB)
