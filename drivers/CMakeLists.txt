bisector_folder_library(drivers bisector::core Boost::headers)

# The two transports that speak to the kernel's device interfaces are their own (object)
# targets behind their options: only their file sees libusb's headers or the CAN socket API,
# and only it gets the option's define. Their objects go into bisector_drivers (open.cpp's
# table of driver kinds calls them); a build without one gets its "not in this build" error.
get_target_property(drivers_srcs bisector_drivers SOURCES)
list(FILTER drivers_srcs EXCLUDE REGEX "/transport/(usb|can)_transport\\.cpp$")
set_property(TARGET bisector_drivers PROPERTY SOURCES ${drivers_srcs})
foreach(kind usb can)
  add_library(bisector_drivers_${kind} OBJECT ${CMAKE_CURRENT_SOURCE_DIR}/src/transport/${kind}_transport.cpp)
  set_target_properties(bisector_drivers_${kind} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_include_directories(bisector_drivers_${kind} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include
                             ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(bisector_drivers_${kind} PRIVATE bisector::core Boost::headers bisector_options)
  target_sources(bisector_drivers PRIVATE $<TARGET_OBJECTS:bisector_drivers_${kind}>)
endforeach()
if(BISECTOR_WITH_LIBUSB)
  target_link_libraries(bisector_drivers_usb PRIVATE PkgConfig::LIBUSB)
  target_compile_definitions(bisector_drivers_usb PRIVATE BISECTOR_WITH_LIBUSB=1)
  # A static library: its users link libusb (the installed package finds it, BisectorInstall).
  target_link_libraries(bisector_drivers PRIVATE PkgConfig::LIBUSB)
endif()
if(BISECTOR_WITH_SOCKETCAN)
  target_compile_definitions(bisector_drivers_can PRIVATE BISECTOR_WITH_SOCKETCAN=1)
endif()
