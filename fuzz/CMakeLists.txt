# Each fuzz/fuzz_*.cpp is a libFuzzer target (configure with CXX=clang++ -DBISECTOR_FUZZ=ON).
#
# The parsers under test are compiled once more into a library of their own: these files
# only, not the whole core/drivers/replay libraries (transports, BVH retargeting, the
# session writer...), which keeps the clang build (ASan, UBSan, coverage on every file) to a
# few minutes in CI. A parser that comes to need another file fails to link here: add it.
set(parser_srcs
    core/src/data_dir.cpp
    core/src/rig.cpp
    core/src/sample.cpp
    drivers/src/source.cpp
    drivers/src/clock_filter.cpp
    drivers/src/canhub/candump.cpp
    drivers/src/canhub/codec.cpp
    drivers/src/canhub/protocol.cpp
    drivers/src/polhemus/codec.cpp
    drivers/src/polhemus/records.cpp
    drivers/src/flock/codec.cpp
    replay/src/bvh_object.cpp
    replay/src/bvh_parser.cpp
    replay/src/session_codec.cpp
    replay/src/session_reader.cpp
    replay/src/session_summary.cpp
    monitor/src/protocol.cpp)
list(TRANSFORM parser_srcs PREPEND ${PROJECT_SOURCE_DIR}/)
add_library(bisector_fuzz_parsers STATIC ${parser_srcs})
foreach(dir core drivers replay monitor)
  target_include_directories(bisector_fuzz_parsers PUBLIC ${PROJECT_SOURCE_DIR}/${dir}/include
                                                   PRIVATE ${PROJECT_SOURCE_DIR}/${dir}/src)
endforeach()
target_compile_definitions(bisector_fuzz_parsers PRIVATE BISECTOR_SOURCE_DATA_DIR="${BISECTOR_CONFIG_DIR}"
                                                   BISECTOR_BUILD_DIR="${CMAKE_BINARY_DIR}")
find_package(nlohmann_json 3 REQUIRED)
target_link_libraries(bisector_fuzz_parsers
  PUBLIC Eigen3::Eigen tomlplusplus::tomlplusplus spdlog::spdlog Boost::headers ZLIB::ZLIB nlohmann_json::nlohmann_json
  PRIVATE bisector_options)

file(GLOB fsrcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
foreach(f ${fsrcs})
  get_filename_component(base ${f} NAME_WE)
  add_executable(${base} ${f})
  target_compile_options(${base} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(${base} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${base} PRIVATE bisector_fuzz_parsers bisector_options)
endforeach()
