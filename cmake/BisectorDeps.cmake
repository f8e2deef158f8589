# Every third-party dependency, from Debian 12's packages (see scripts/install-deps.sh).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Qhull REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(spdlog REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(assimp REQUIRED)
find_package(ZLIB REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBPQ REQUIRED IMPORTED_TARGET libpq)
find_package(benchmark QUIET)
find_path(NANOFLANN_INCLUDE_DIR nanoflann.hpp REQUIRED)

# Optional hardware backends: on by default only where their library or header is found.
pkg_check_modules(LIBUSB QUIET IMPORTED_TARGET libusb-1.0)
include(CheckIncludeFileCXX)
check_include_file_cxx(linux/can/raw.h BISECTOR_HAVE_CAN_H)
pkg_check_modules(UMOCKDEV QUIET IMPORTED_TARGET umockdev-1.0)
option(BISECTOR_WITH_LIBUSB "Polhemus USB transport (libusb-1.0)" ${LIBUSB_FOUND})
option(BISECTOR_WITH_SOCKETCAN "CAN hub transport (SocketCAN)" ${BISECTOR_HAVE_CAN_H})
option(BISECTOR_WITH_UMOCKDEV "USB tests against umockdev-emulated devices" ${UMOCKDEV_FOUND})
# Drawing (viz/: session renders, the IBS picture, the evaluation plots): Cairo, only in
# viz/src/canvas_cairo.cpp. Without it the drawing commands say so and everything else works.
pkg_check_modules(CAIRO QUIET IMPORTED_TARGET cairo)
option(BISECTOR_WITH_CAIRO "Drawing PNG pictures and plots (Cairo)" ${CAIRO_FOUND})
if(BISECTOR_WITH_CAIRO AND NOT CAIRO_FOUND)
  message(FATAL_ERROR "BISECTOR_WITH_CAIRO=ON but pkg-config finds no cairo (libcairo2-dev); "
                      "configure with -DBISECTOR_WITH_CAIRO=OFF to build without drawing")
endif()
