# The eval test asks the viz library whether this build can draw (BISECTOR_WITH_CAIRO).
target_link_libraries(apps_tests PRIVATE bisector::viz)
# The info test writes a foreign SQLite file to see it refused.
target_link_libraries(apps_tests PRIVATE SQLite::SQLite3)
# The eval-online CLI test (a whole-dataset check, its own slow executable) reads JSON.
target_link_libraries(apps_slow_tests PRIVATE nlohmann_json::nlohmann_json)
