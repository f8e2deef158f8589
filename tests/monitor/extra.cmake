# The monitor's tests link its library (and, through it, nlohmann-json).
target_link_libraries(monitor_tests PRIVATE bisector::monitor)
