# The eval test asks the viz library whether this build can draw (BISECTOR_WITH_CAIRO).
if(TARGET apps_test_cli_eval)
  target_link_libraries(apps_test_cli_eval PRIVATE bisector::viz)
endif()
