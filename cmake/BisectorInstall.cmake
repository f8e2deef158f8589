# Installing and packaging: `cmake --install BUILD --prefix P` and `cpack -G DEB` (in BUILD).
#
#   P/bin/bisector                         the command line
#   P/share/bisector/{pipeline,rig,objects,bvh}   its data (found relative to the binary)
#   P/share/bisector/udev/70-polhemus.rules       USB access to the Polhemus units (not enabled)
#   P/lib/libbisector_*.a, P/include/bisector/    the libraries and their public headers
#   P/lib/cmake/bisector/                  find_package(bisector CONFIG): bisector::core, ...
#   P/lib/pkgconfig/bisector.pc            pkg-config --cflags --libs --static bisector
#   P/lib/python3.11/dist-packages/bisector*.so   the Python module (BISECTOR_PYTHON)
#
# Two components, which the Debian package turns into two packages: "runtime" (bisector:
# binary, data, Python module) and "dev" (bisector-dev: libraries, headers, CMake and
# pkg-config files).
include(CMakePackageConfigHelpers)

set(BISECTOR_DATA_INSTALL_DIR ${CMAKE_INSTALL_DATADIR}/bisector)
set(BISECTOR_CMAKE_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/bisector)

install(TARGETS bisector RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime)
if(TARGET bisector_python)
  install(TARGETS bisector_python LIBRARY DESTINATION ${BISECTOR_PYTHON_INSTALL_DIR} COMPONENT runtime)
endif()
foreach(sub pipeline rig objects bvh)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/config/${sub} DESTINATION ${BISECTOR_DATA_INSTALL_DIR}
          COMPONENT runtime)
endforeach()
install(FILES ${PROJECT_SOURCE_DIR}/packaging/udev/70-polhemus.rules
              ${PROJECT_SOURCE_DIR}/packaging/udev/README
        DESTINATION ${BISECTOR_DATA_INSTALL_DIR}/udev COMPONENT runtime)

# The libraries, bisector_options (linked privately, so named in their link interface) and
# the public headers of every folder.
get_property(bisector_libs GLOBAL PROPERTY BISECTOR_FOLDER_LIBRARIES)
set_target_properties(bisector_options PROPERTIES EXPORT_NAME options)
install(TARGETS ${bisector_libs} bisector_options EXPORT bisectorTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
foreach(lib ${bisector_libs})
  string(REPLACE "bisector_" "" folder ${lib})
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${folder}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
          COMPONENT dev FILES_MATCHING PATTERN "*.h")
endforeach()
install(FILES ${PROJECT_BINARY_DIR}/core/include/bisector/version.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/bisector COMPONENT dev)
install(EXPORT bisectorTargets NAMESPACE bisector:: DESTINATION ${BISECTOR_CMAKE_INSTALL_DIR}
        COMPONENT dev)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/bisectorConfig.cmake.in
  ${PROJECT_BINARY_DIR}/bisectorConfig.cmake INSTALL_DESTINATION ${BISECTOR_CMAKE_INSTALL_DIR}
  PATH_VARS BISECTOR_DATA_INSTALL_DIR)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/bisectorConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/bisectorConfig.cmake ${PROJECT_BINARY_DIR}/bisectorConfigVersion.cmake
        DESTINATION ${BISECTOR_CMAKE_INSTALL_DIR} COMPONENT dev)

# pkg-config: the libraries are static, so their dependencies are Requires (not .private).
set(BISECTOR_PC_REQUIRES "eigen3 tomlplusplus spdlog zlib qhull_r assimp sqlite3 libpq")
if(BISECTOR_WITH_CAIRO)
  string(APPEND BISECTOR_PC_REQUIRES " cairo")
endif()
if(BISECTOR_WITH_LIBUSB)
  string(APPEND BISECTOR_PC_REQUIRES " libusb-1.0")
endif()
# Relocatable: the prefix is found from the .pc file's own place (the package installs to /usr,
# a `cmake --install --prefix P` anywhere).
file(RELATIVE_PATH BISECTOR_PC_TO_PREFIX /${CMAKE_INSTALL_LIBDIR}/pkgconfig /)
string(REGEX REPLACE "/$" "" BISECTOR_PC_TO_PREFIX "${BISECTOR_PC_TO_PREFIX}")
configure_file(${PROJECT_SOURCE_DIR}/cmake/bisector.pc.in ${PROJECT_BINARY_DIR}/bisector.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/bisector.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig
        COMPONENT dev)

# --- Debian packages (cpack -G DEB) ---
set(CPACK_PACKAGE_NAME bisector)
set(CPACK_PACKAGE_VENDOR "bisector")
set(CPACK_PACKAGE_CONTACT "bisector maintainers <bisector@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "live human-object interaction recognition with the Interaction Bisector Surface")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL runtime dev)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_NAME bisector)
set(CPACK_DEBIAN_DEV_PACKAGE_NAME bisector-dev)
set(CPACK_DEBIAN_DEV_PACKAGE_SECTION libdevel)
# The Python module links no libpython (extension modules never do): its needs by hand.
if(BISECTOR_PYTHON)
  math(EXPR py_next "${Python3_VERSION_MINOR} + 1")
  set(CPACK_DEBIAN_RUNTIME_PACKAGE_DEPENDS
      "python3 (>= ${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}), python3 (<< ${Python3_VERSION_MAJOR}.${py_next}), python3-numpy")
endif()
set(CPACK_DEBIAN_RUNTIME_PACKAGE_SUGGESTS "python3-matplotlib")
# The static libraries need their dependencies' development packages to link against.
set(CPACK_DEBIAN_DEV_PACKAGE_DEPENDS
    "bisector (= ${PROJECT_VERSION}), libeigen3-dev, libqhull-dev, libtomlplusplus-dev, libspdlog-dev, libboost-dev, nlohmann-json3-dev, libsqlite3-dev, libpq-dev, libassimp-dev, zlib1g-dev, libusb-1.0-0-dev, pkg-config")
if(BISECTOR_WITH_CAIRO)
  string(APPEND CPACK_DEBIAN_DEV_PACKAGE_DEPENDS ", libcairo2-dev")
endif()
set(CPACK_COMPONENT_RUNTIME_DESCRIPTION
    "the bisector command line, its data (configuration, object meshes, BVH maps), the Python module and the Polhemus udev rule")
set(CPACK_COMPONENT_DEV_DESCRIPTION
    "static libraries, headers, CMake package (find_package(bisector)) and pkg-config file of bisector")
set(CPACK_GENERATOR DEB)
include(CPack)
