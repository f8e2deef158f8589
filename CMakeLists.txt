cmake_minimum_required(VERSION 3.25)
project(bisector VERSION 0.1.0 LANGUAGES C CXX)

# bisector: live human-object interaction recognition with the Interaction Bisector Surface.
# One library target per folder (core, drivers, replay, pipeline, synth, recognizer, viz, monitor), the
# `bisector` binary in apps/, Catch2 tests in tests/, benchmarks in bench/, fuzzers in fuzz/.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

# Line tables only (-g1) in the default build: backtraces and profiles keep file:line, and the
# build takes about half the time of full debug info (-g) on the test sources.
if(CMAKE_CXX_FLAGS_RELWITHDEBINFO STREQUAL "-O2 -g -DNDEBUG")
  set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O2 -g1 -DNDEBUG" CACHE STRING "Flags of RelWithDebInfo builds" FORCE)
  set(CMAKE_C_FLAGS_RELWITHDEBINFO "-O2 -g1 -DNDEBUG" CACHE STRING "Flags of RelWithDebInfo builds" FORCE)
endif()

option(BISECTOR_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(BISECTOR_TESTS "Build the Catch2 tests" ON)
option(BISECTOR_BENCH "Build the benchmarks" ON)
option(BISECTOR_FUZZ "Build libFuzzer targets (needs clang)" OFF)
# The Python module (python/, pybind11): on by default where pybind11 and numpy are found,
# except in sanitizer builds (the interpreter is not instrumented). It is built for Debian's
# interpreter (its python3-numpy, python3-pytest), not for one found first on PATH.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the module is built for")
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module NumPy QUIET)
find_package(pybind11 CONFIG QUIET)
set(bisector_python_default OFF)
if(pybind11_FOUND AND Python3_NumPy_FOUND AND NOT BISECTOR_SANITIZE)
  set(bisector_python_default ON)
endif()
option(BISECTOR_PYTHON "Build the Python module (pybind11, numpy)" ${bisector_python_default})
# Debian's python3.11 looks in PREFIX/lib/python3.11/dist-packages for both /usr and /usr/local
# (its unversioned lib/python3/dist-packages only under /usr); the module is for 3.11 only.
if(Python3_FOUND)
  set(BISECTOR_PYTHON_INSTALL_DIR "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages"
      CACHE STRING "Where the Python module is installed, relative to the prefix")
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(BisectorDeps)
include(BisectorTargets)

# Where the bundled configuration (rig, pipeline, object meshes) lives, for defaults.
set(BISECTOR_CONFIG_DIR "${CMAKE_CURRENT_SOURCE_DIR}/config")

add_subdirectory(core)
add_subdirectory(drivers)
add_subdirectory(replay)
add_subdirectory(pipeline)
add_subdirectory(synth)
add_subdirectory(recognizer)
add_subdirectory(live)
add_subdirectory(viz)
add_subdirectory(monitor)
add_subdirectory(web)
add_subdirectory(apps)
if(BISECTOR_PYTHON)
  add_subdirectory(python)
endif()
if(BISECTOR_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(BISECTOR_BENCH AND benchmark_FOUND)
  add_subdirectory(bench)
endif()
if(BISECTOR_FUZZ)
  add_subdirectory(fuzz)
endif()
include(BisectorInstall)

message(STATUS "bisector options:")
foreach(opt BISECTOR_SANITIZE BISECTOR_TESTS BISECTOR_BENCH BISECTOR_FUZZ BISECTOR_PYTHON
            BISECTOR_WITH_LIBUSB BISECTOR_WITH_SOCKETCAN BISECTOR_WITH_UMOCKDEV BISECTOR_WITH_CAIRO)
  message(STATUS "  ${opt} = ${${opt}}")
endforeach()
