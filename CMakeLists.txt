cmake_minimum_required(VERSION 3.25)
project(quadrics VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(QUADRICS_WERROR "Treat warnings as errors" OFF)
option(QUADRICS_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(QUADRICS_FUZZ "Build libFuzzer targets (needs clang)" OFF)
option(QUADRICS_BUILD_TESTS "Build tests" ON)
option(QUADRICS_BUILD_BENCH "Build benchmarks" ON)

add_compile_options(-Wall -Wextra)
# No FMA contraction: the packet kernel's AVX-512 and AVX2 clones must round exactly as the
# scalar kernel does (see quadric_core/lane_math.hpp).
add_compile_options(-ffp-contract=off)
if(QUADRICS_WERROR)
  add_compile_options(-Werror)
endif()
if(QUADRICS_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(QUADRICS_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(TBB REQUIRED)
find_package(embree 3.13 REQUIRED)
find_package(OpenImageIO REQUIRED)
# Debian 12's OpenImageIO config lists /usr/include/opencv4 as an include directory although
# libopenimageio-dev does not depend on OpenCV; drop missing directories instead of pulling
# in OpenCV's headers.
get_target_property(_oiio_includes OpenImageIO::OpenImageIO INTERFACE_INCLUDE_DIRECTORIES)
list(FILTER _oiio_includes EXCLUDE REGEX "opencv")
set_target_properties(OpenImageIO::OpenImageIO PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_oiio_includes}")
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(nanoflann REQUIRED)
find_package(tinyobjloader REQUIRED)

include(cmake/QuadricsLibrary.cmake)

# The libraries, each depending only on those before it (docs/architecture.md), and the CLI.
foreach(folder util quadric_core io mesh reconstruct embree_quadrics renderer image_io viewer cli)
  add_subdirectory(${folder})
endforeach()

if(QUADRICS_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
