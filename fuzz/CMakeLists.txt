# Each fuzz/fuzz_*.cpp is a libFuzzer target (configure with CXX=clang++ -DBISECTOR_FUZZ=ON).
file(GLOB fsrcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
foreach(f ${fsrcs})
  get_filename_component(base ${f} NAME_WE)
  add_executable(${base} ${f})
  target_compile_options(${base} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(${base} PRIVATE -fsanitize=fuzzer,address,undefined)
  # The parsers under test live in drivers/ and replay/: linking only those keeps the fuzz
  # build (clang, ASan, UBSan, coverage on every file) small enough for CI.
  target_link_libraries(${base} PRIVATE bisector::replay bisector_options)
endforeach()
