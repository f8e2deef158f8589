# The sinks' test parses their JSON lines.
target_link_libraries(live_tests PRIVATE nlohmann_json::nlohmann_json)
