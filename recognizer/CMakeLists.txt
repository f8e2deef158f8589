bisector_folder_library(recognizer bisector::pipeline SQLite::SQLite3 PkgConfig::CAIRO)
