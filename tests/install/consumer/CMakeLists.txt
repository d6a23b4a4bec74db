# The consumer of an installed hdr3d (tests/install/install_test.sh): find_package(hdr3d).
cmake_minimum_required(VERSION 3.18)
project(hdr3d_consumer LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(hdr3d 0.1 REQUIRED)
add_executable(consumer main.cc)
target_link_libraries(consumer PRIVATE hdr3d::hdr3d)
