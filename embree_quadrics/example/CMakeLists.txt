# Builds against an installed embree_quadrics:
#   cmake -S <prefix>/share/embree_quadrics/example -B build -DCMAKE_PREFIX_PATH=<prefix>
cmake_minimum_required(VERSION 3.20)
project(embree_quadrics_example LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(embree_quadrics REQUIRED)
add_executable(quadrics_example main.cpp)
target_link_libraries(quadrics_example PRIVATE embree_quadrics::embree_quadrics)
