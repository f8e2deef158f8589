bisector_folder_library(recognizer bisector::pipeline bisector::replay)
# SQLite: included by sql_sqlite.cpp only.
target_link_libraries(bisector_recognizer PRIVATE SQLite::SQLite3)
# libpq: included by sql_postgres.cpp only.
target_link_libraries(bisector_recognizer PRIVATE PkgConfig::LIBPQ)
