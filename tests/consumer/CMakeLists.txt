# A tiny project that uses libgeom the way a CAD tool would: find_package.
cmake_minimum_required(VERSION 3.25)
project(libgeom_consumer LANGUAGES CXX)
find_package(libgeom 0.1 CONFIG REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE libgeom::geom)
