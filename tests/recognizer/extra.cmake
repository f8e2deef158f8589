# The log test writes a schema-2 database file directly, to see it migrated on open.
target_link_libraries(recognizer_tests PRIVATE SQLite::SQLite3)
