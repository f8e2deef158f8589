# The eval test asks the viz library whether this build can draw (BISECTOR_WITH_CAIRO).
target_link_libraries(apps_tests PRIVATE bisector::viz)
