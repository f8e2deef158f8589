# The USB tests run libusb against umockdev-emulated devices: they need the umockdev API and
# its preload library loaded ahead of libc (libusb's own tests link it the same way). The
# preload passes every call through unless the process made a testbed, which only the USB
# test cases do (each ctest test is its own process).
if(BISECTOR_WITH_UMOCKDEV AND BISECTOR_WITH_LIBUSB)
  target_link_libraries(drivers_tests PRIVATE PkgConfig::UMOCKDEV
                        -Wl,--no-as-needed umockdev-preload -Wl,--as-needed)
else()
  # Without umockdev or libusb the USB test cannot run: it is built as a skip.
  target_compile_definitions(drivers_tests PRIVATE BISECTOR_NO_UMOCKDEV=1)
endif()
# SourceQueue is a header private to the drivers library.
target_include_directories(drivers_tests PRIVATE ${CMAKE_SOURCE_DIR}/drivers/src)
