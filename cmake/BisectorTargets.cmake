# Shared compile options and the helper that makes one library per source folder.
include(GNUInstallDirs)
add_library(bisector_options INTERFACE)
target_compile_options(bisector_options INTERFACE
  $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wpedantic -Wno-unused-parameter>)
# Warnings as errors: off for users (a newer compiler's new warning must not break their
# build); scripts/test.sh turns it on for its normal and sanitizer builds, so CI fails on one.
option(BISECTOR_WERROR "Treat compiler warnings as errors" OFF)
if(BISECTOR_WERROR)
  target_compile_options(bisector_options INTERFACE $<$<COMPILE_LANGUAGE:CXX>:-Werror>)
endif()
if(BISECTOR_SANITIZE)
  target_compile_options(bisector_options INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(bisector_options INTERFACE -fsanitize=address,undefined)
  # GCC 12-14 under -fsanitize=address: -Wmaybe-uninitialized false positives inside libstdc++'s
  # <regex> (GCC PR 105616); the normal build keeps the warning.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(bisector_options INTERFACE $<$<COMPILE_LANGUAGE:CXX>:-Wno-maybe-uninitialized>)
  endif()
endif()
# Fuzzing: every library is instrumented for coverage (not only the fuzz target's own file),
# or libFuzzer cannot see which branches of the parsers an input reached.
if(BISECTOR_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "BISECTOR_FUZZ needs clang (configure with CC=clang CXX=clang++)")
  endif()
  target_compile_options(bisector_options INTERFACE -fsanitize=fuzzer-no-link)
endif()
target_link_libraries(bisector_options INTERFACE Threads::Threads)

# bisector_folder_library(NAME DEPS...): a static library from NAME/src/*.cpp with public
# headers in NAME/include, aliased bisector::NAME.
function(bisector_folder_library name)
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
  if(NOT srcs)  # a folder whose sources are not written yet still makes a (empty) library
    set(srcs ${CMAKE_BINARY_DIR}/bisector_empty.cpp)
    file(WRITE ${srcs} "// intentionally empty\n")
  endif()
  add_library(bisector_${name} STATIC ${srcs})
  add_library(bisector::${name} ALIAS bisector_${name})
  target_include_directories(bisector_${name}
    PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
           $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
    PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(bisector_${name} PUBLIC ${ARGN} PRIVATE bisector_options)
  # Exported as bisector::NAME (cmake/BisectorInstall.cmake installs every folder library).
  set_target_properties(bisector_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME ${name})
  set_property(GLOBAL APPEND PROPERTY BISECTOR_FOLDER_LIBRARIES bisector_${name})
endfunction()
