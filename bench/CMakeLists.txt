# Each bench/bench_*.cpp is one Google Benchmark executable; `bench/run` runs them all.
file(GLOB bsrcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(b ${bsrcs})
  get_filename_component(base ${b} NAME_WE)
  add_executable(${base} ${b})
  target_link_libraries(${base} PRIVATE bisector::live bisector::synth benchmark::benchmark
                        bisector_options)
  target_compile_definitions(${base} PRIVATE BISECTOR_SHARED_DATA="${CMAKE_SOURCE_DIR}/../shared/data")
endforeach()
# bench_live also measures the monitor (a real server and WebSocket client).
if(TARGET bench_live)
  target_link_libraries(bench_live PRIVATE bisector::monitor)
endif()
