# tests/normals: the kd-tree (PointIndex) and normal estimation / orientation.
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
gtest_discover_tests(test_normals_meshes DISCOVERY_TIMEOUT 60)
