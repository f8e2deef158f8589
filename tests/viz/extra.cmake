# The viz tests link its library (the canvas, plots, renderers and writers).
foreach(t viz_test_canvas viz_test_plots viz_test_ibs_export viz_test_session_render)
  if(TARGET ${t})
    target_link_libraries(${t} PRIVATE bisector::viz)
  endif()
endforeach()
