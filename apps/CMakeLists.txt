file(GLOB app_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(bisector ${app_srcs})
target_link_libraries(bisector PRIVATE bisector::recognizer CLI11::CLI11 bisector_options)
