# The salvage test compresses damaged blocks itself.
target_link_libraries(replay_tests PRIVATE ZLIB::ZLIB)
