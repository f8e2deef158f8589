# One test executable per tests/<folder>/test_*.cpp, each registered with ctest through
# catch_discover_tests. A folder may add an extra.cmake for special link needs.
find_package(Catch2 2 REQUIRED)
include(Catch)
add_library(bisector_catch_main OBJECT catch_main.cpp)
target_link_libraries(bisector_catch_main PUBLIC Catch2::Catch2 PRIVATE bisector_options)
# Each test process's scratch directory lives under this one (tests/test_tmp.h).
target_compile_definitions(bisector_catch_main PRIVATE BISECTOR_TEST_TMP_BASE="${CMAKE_CURRENT_BINARY_DIR}/tmp")

# Whole-dataset checks: run in the normal build, left out of the sanitizer pass (-LE slow).
set(BISECTOR_SLOW_TESTS test_synth test_continuous_replay)
set(BISECTOR_SHARED_DATA "${CMAKE_SOURCE_DIR}/../shared/data")
function(bisector_add_test src)
  get_filename_component(dir ${src} DIRECTORY)
  get_filename_component(folder ${dir} NAME)
  get_filename_component(base ${src} NAME_WE)
  set(tgt ${folder}_${base})
  add_executable(${tgt} ${src} $<TARGET_OBJECTS:bisector_catch_main>)
  target_link_libraries(${tgt} PRIVATE bisector::recognizer bisector::synth Catch2::Catch2 bisector_options)
  target_compile_definitions(${tgt} PRIVATE
    BISECTOR_SHARED_DATA="${BISECTOR_SHARED_DATA}"
    BISECTOR_BINARY="$<TARGET_FILE:bisector>")
  target_include_directories(${tgt} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  add_dependencies(${tgt} bisector)
  # One label per test: catch_discover_tests splits a list value into separate property
  # arguments (so "replay;slow" set only "replay", and the sanitizer pass ran the slow tests).
  set(labels ${folder})
  if(base IN_LIST BISECTOR_SLOW_TESTS)
    set(labels slow)
  endif()
  catch_discover_tests(${tgt} TEST_PREFIX "${folder}/" PROPERTIES LABELS "${labels}" DISCOVERY_TIMEOUT 60)
  set(BISECTOR_LAST_TEST ${tgt} PARENT_SCOPE)
endfunction()
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/tmp)
foreach(folder core drivers replay pipeline synth recognizer viz monitor apps integration)
  file(GLOB tsrcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/test_*.cpp)
  foreach(t ${tsrcs})
    bisector_add_test(${t})
  endforeach()
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/extra.cmake)
    include(${CMAKE_CURRENT_SOURCE_DIR}/${folder}/extra.cmake)
  endif()
endforeach()

# The Python module's pytest suite (tests/python/run.sh: exit 5, no tests collected, passes).
if(TARGET bisector_python)
  add_test(NAME python/pytest COMMAND bash ${CMAKE_SOURCE_DIR}/tests/python/run.sh ${CMAKE_BINARY_DIR})
  set_tests_properties(python/pytest PROPERTIES LABELS python TIMEOUT 600)
endif()

# The monitor page in headless chromium (tests/web/run.sh; exit 77, skipped, only without
# chromium or web/node_modules). It needs the bundled page (web/) and the binary. Labelled slow
# too: it runs in the normal build (its C++ side, the server, is under the sanitizers in
# tests/monitor/; an ASan binary indexing its database would take most of the pass's time).
add_test(NAME web/e2e COMMAND bash ${CMAKE_SOURCE_DIR}/tests/web/run.sh ${CMAKE_BINARY_DIR} $<TARGET_FILE:bisector>)
set_tests_properties(web/e2e PROPERTIES LABELS "web;slow" TIMEOUT 900 SKIP_RETURN_CODE 77)

# The module graph from the code's includes (scripts/architecture.py, docs/architecture.md): no
# cycle, no arrow upward, each third-party library only in its adapter.
find_package(Python3 COMPONENTS Interpreter QUIET)
if(Python3_Interpreter_FOUND)
  add_test(NAME architecture/modules COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/scripts/architecture.py --check)
  set_tests_properties(architecture/modules PROPERTIES LABELS architecture)
endif()
