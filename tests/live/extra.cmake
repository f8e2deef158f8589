# The sinks' test parses their JSON lines.
target_link_libraries(live_tests PRIVATE nlohmann_json::nlohmann_json)
# The stages' pieces (live/src/stages.h) are tested directly.
target_include_directories(live_tests PRIVATE ${CMAKE_SOURCE_DIR}/live/src)
