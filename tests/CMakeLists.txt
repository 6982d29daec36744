find_package(GTest REQUIRED)
include(GoogleTest)

# One folder per library, named like the library's folder, each adding its own test
# executables (test_<library>, the slow ones apart); test files are test_<source file>.cpp.
# support/ is the header-only quadrics_test_support (analytic models, I/O test helpers).
add_subdirectory(support)
add_subdirectory(util)
add_subdirectory(core)
add_subdirectory(io)
add_subdirectory(mesh)
add_subdirectory(reconstruct)
add_subdirectory(embree_quadrics)
add_subdirectory(renderer)
add_subdirectory(image_io)
add_subdirectory(cli)
if(QUADRICS_FUZZ)
  add_subdirectory(fuzz)
endif()
if(QUADRICS_BUILD_BENCH)
  add_subdirectory(bench)
endif()
