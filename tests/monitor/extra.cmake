# The monitor's tests link its library (and, through it, nlohmann-json).
foreach(t monitor_test_protocol monitor_test_server)
  if(TARGET ${t})
    target_link_libraries(${t} PRIVATE bisector::monitor)
  endif()
endforeach()
