# The viz tests link its library (the canvas, plots, renderers and writers).
target_link_libraries(viz_tests PRIVATE bisector::viz)
