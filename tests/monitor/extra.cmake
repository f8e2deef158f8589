# The monitor's tests link its library (and, through it, nlohmann-json).
foreach(t monitor_test_protocol monitor_test_server monitor_test_viewer monitor_test_live_monitor)
  if(TARGET ${t})
    target_link_libraries(${t} PRIVATE bisector::monitor)
  endif()
endforeach()
