find_package(GTest REQUIRED)
include(GoogleTest)

# One folder per library, named like the library's folder, each adding its own test
# executables (test_<library>, the slow ones apart); test files are test_<source file>.cpp.
# support/ is the header-only quadrics_test_support (analytic models, I/O test helpers).
foreach(folder support util core io mesh reconstruct embree_quadrics renderer image_io viewer cli)
  add_subdirectory(${folder})
endforeach()
if(QUADRICS_FUZZ)
  add_subdirectory(fuzz)
endif()
if(QUADRICS_BUILD_BENCH)
  add_subdirectory(bench)
endif()
