# The Python module `bisector` (pybind11; the only place that includes pybind11). Built into
# BUILD/python/ so that `PYTHONPATH=BUILD/python python3 -c 'import bisector'` works from the
# build tree; installed to BISECTOR_PYTHON_INSTALL_DIR with the runtime package.
file(GLOB py_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
pybind11_add_module(bisector_python MODULE ${py_srcs})
set_target_properties(bisector_python PROPERTIES OUTPUT_NAME bisector
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
target_link_libraries(bisector_python PRIVATE bisector::live Python3::NumPy bisector_options)
# pybind11 sets -fvisibility=hidden; our static libraries are compiled without it, which is
# what the linker expects of them (nothing of them is exported but PyInit_bisector).
message(STATUS "Python module: ${Python3_EXECUTABLE} (${Python3_VERSION}), pybind11 ${pybind11_VERSION}, numpy ${Python3_NumPy_VERSION}")
