# A program built against the installed bisector package, as a user's project would be:
#   cmake -S tests/package/consumer -B B -DCMAKE_PREFIX_PATH=PREFIX && cmake --build B
cmake_minimum_required(VERSION 3.25)
project(bisector_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(bisector 0.1 CONFIG REQUIRED)
add_executable(one_feature one_feature.cpp)
target_link_libraries(one_feature PRIVATE bisector::pipeline bisector::replay)
target_compile_options(one_feature PRIVATE -Wall -Wextra)
message(STATUS "bisector ${bisector_VERSION} from ${bisector_DIR}, data ${bisector_DATA_DIR}")
