# The tests: one executable per module folder (below), each TEST_CASE its own ctest test.
find_package(Catch2 2 REQUIRED)
include(Catch)
add_library(bisector_catch_main OBJECT catch_main.cpp)
target_link_libraries(bisector_catch_main PUBLIC Catch2::Catch2 PRIVATE bisector_options)
# Each test process's scratch directory lives under this one (tests/test_tmp.h).
target_compile_definitions(bisector_catch_main PRIVATE BISECTOR_TEST_TMP_BASE="${CMAKE_CURRENT_BINARY_DIR}/tmp")

# Whole-dataset checks: built as their folder's second executable, labelled slow, run in the
# normal build and left out of the sanitizer pass (-LE slow).
set(BISECTOR_SLOW_TESTS test_synth test_continuous_replay test_cli_eval_online)
# The shared real captures (../shared/data beside the source tree); tests that need them say they
# are skipped without them. -DBISECTOR_SHARED_DATA=/nonexistent checks that on any machine.
set(BISECTOR_SHARED_DATA "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH "The shared data folder (real captures) the tests may use")
# bisector_add_tests(TARGET LABEL FOLDER SOURCES...): one executable, each of its TEST_CASEs
# registered with ctest as FOLDER/<name> and run as its own process.
function(bisector_add_tests tgt label folder)
  add_executable(${tgt} ${ARGN} $<TARGET_OBJECTS:bisector_catch_main>)
  target_link_libraries(${tgt} PRIVATE bisector::live bisector::synth Catch2::Catch2 bisector_options)
  target_compile_definitions(${tgt} PRIVATE
    BISECTOR_SHARED_DATA="${BISECTOR_SHARED_DATA}"
    BISECTOR_BINARY="$<TARGET_FILE:bisector>")
  target_include_directories(${tgt} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  add_dependencies(${tgt} bisector)
  # One label per test: catch_discover_tests splits a list value into separate property
  # arguments (so "replay;slow" set only "replay", and the sanitizer pass ran the slow tests).
  catch_discover_tests(${tgt} TEST_PREFIX "${folder}/" PROPERTIES LABELS "${label}" DISCOVERY_TIMEOUT 60)
endfunction()
# One test executable per module folder, tests/<folder>/test_*.cpp (FOLDER_tests), and
# FOLDER_slow_tests for its whole-dataset checks. A folder may add an extra.cmake for its
# special link needs.
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/tmp)
foreach(folder core drivers replay pipeline synth recognizer live viz monitor apps integration)
  file(GLOB tsrcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/test_*.cpp)
  set(fast)
  set(slow)
  foreach(t ${tsrcs})
    get_filename_component(base ${t} NAME_WE)
    if(base IN_LIST BISECTOR_SLOW_TESTS)
      list(APPEND slow ${t})
    else()
      list(APPEND fast ${t})
    endif()
  endforeach()
  if(fast)
    bisector_add_tests(${folder}_tests ${folder} ${folder} ${fast})
  endif()
  if(slow)
    bisector_add_tests(${folder}_slow_tests slow ${folder} ${slow})
  endif()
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
