bisector_folder_library(recognizer bisector::pipeline SQLite::SQLite3 PkgConfig::CAIRO)
# libpq: included by sql_postgres.cpp only.
target_link_libraries(bisector_recognizer PRIVATE PkgConfig::LIBPQ)
