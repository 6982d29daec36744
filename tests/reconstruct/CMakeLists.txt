# Reconstruction tests: kernels, fits on analytic surfaces, subdivision, determinism, degenerate
# input. Synthetic clouds are generated in the tests (synthetic.hpp).
add_executable(test_reconstruct test_weights.cpp test_fit.cpp test_subdivision.cpp
  test_reconstruct.cpp)
target_link_libraries(test_reconstruct PRIVATE quadrics_reconstruct quadric_core GTest::gtest_main
  TBB::tbb)
target_compile_definitions(test_reconstruct PRIVATE QUADRICS_DATA_DIR="${PROJECT_SOURCE_DIR}/scenes/data")
gtest_discover_tests(test_reconstruct DISCOVERY_TIMEOUT 60)
