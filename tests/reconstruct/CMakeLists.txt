# tests/reconstruct: kernels, fits on analytic surfaces, subdivision, determinism, degenerate
# input (test_reconstruct; synthetic clouds generated in the tests, synthetic.hpp), and, in
# executables of their own, the kd-tree index (PointIndex) and normal estimation / orientation
# on analytic shapes and on sampled meshes (mesh_truth.hpp).
add_executable(test_reconstruct test_weights.cpp test_fit.cpp test_subdivision.cpp test_zero_set.cpp test_noise.cpp test_outliers.cpp
  test_point_errors.cpp test_reconstruct.cpp)
target_link_libraries(test_reconstruct PRIVATE quadrics_reconstruct quadric_core GTest::gtest_main
  TBB::tbb)
target_compile_definitions(test_reconstruct PRIVATE QUADRICS_DATA_DIR="${PROJECT_SOURCE_DIR}/scenes/data")
gtest_discover_tests(test_reconstruct DISCOVERY_TIMEOUT 60)

add_executable(test_spatial_index test_spatial_index.cpp)
target_link_libraries(test_spatial_index PRIVATE quadrics_reconstruct GTest::gtest_main TBB::tbb)
gtest_discover_tests(test_spatial_index DISCOVERY_TIMEOUT 60)

add_executable(test_normals test_normals.cpp)
target_link_libraries(test_normals PRIVATE quadrics_reconstruct GTest::gtest_main TBB::tbb)
target_compile_definitions(test_normals PRIVATE QUADRICS_DATA_DIR="${PROJECT_SOURCE_DIR}/scenes/data")
gtest_discover_tests(test_normals DISCOVERY_TIMEOUT 60)

add_executable(test_normals_meshes test_normals_meshes.cpp)
target_link_libraries(test_normals_meshes PRIVATE quadrics_mesh quadrics_reconstruct GTest::gtest_main TBB::tbb Eigen3::Eigen)
target_compile_definitions(test_normals_meshes PRIVATE QUADRICS_DATA_DIR="${PROJECT_SOURCE_DIR}/scenes/data")
# NO_PRETTY_VALUES: the cases are named by mesh already; the pretty form would append the
# parameter's raw bytes (a pointer: a different ctest name on every build).
gtest_discover_tests(test_normals_meshes DISCOVERY_TIMEOUT 60 NO_PRETTY_VALUES)

# Sharp features: clustering, edge and corner fits, and the synthetic solids (sampled through
# quadrics_mesh) reconstructed with features on and off.
add_executable(test_features test_features.cpp)
target_link_libraries(test_features PRIVATE quadrics_mesh quadrics_reconstruct quadrics_test_support
  GTest::gtest_main TBB::tbb)
gtest_discover_tests(test_features DISCOVERY_TIMEOUT 60)
