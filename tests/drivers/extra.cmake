# The USB tests run libusb against umockdev-emulated devices: they need the umockdev API and
# its preload library loaded ahead of libc (libusb's own tests link it the same way).
if(TARGET drivers_test_polhemus_usb)
  if(BISECTOR_WITH_UMOCKDEV AND BISECTOR_WITH_LIBUSB)
    target_link_libraries(drivers_test_polhemus_usb PRIVATE PkgConfig::UMOCKDEV
                          -Wl,--no-as-needed umockdev-preload -Wl,--as-needed)
  else()
    # Without umockdev or libusb the test cannot run: build it as a skip.
    target_compile_definitions(drivers_test_polhemus_usb PRIVATE BISECTOR_NO_UMOCKDEV=1)
  endif()
endif()
# SourceQueue is a header private to the drivers library.
if(TARGET drivers_test_source_queue)
  target_include_directories(drivers_test_source_queue PRIVATE ${CMAKE_SOURCE_DIR}/drivers/src)
endif()
