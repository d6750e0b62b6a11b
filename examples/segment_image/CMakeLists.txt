# A program outside the project that links ir_terrain's installed core:
#   cmake -S examples/segment_image -B build-example -DCMAKE_PREFIX_PATH=<ir_terrain's install prefix>
cmake_minimum_required(VERSION 3.16)
project(segment_image CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(ir_terrain_core REQUIRED)
add_executable(segment_image segment_image.cpp)
target_link_libraries(segment_image PRIVATE ir_terrain::core)
