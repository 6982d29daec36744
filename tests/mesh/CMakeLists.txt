# tests/mesh: the polygonizer and mesh topology, the mesh sampler.
file(GLOB MESH_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(test_mesh ${MESH_TEST_SOURCES})
target_link_libraries(test_mesh PRIVATE quadrics_mesh quadrics_io quadric_core quadrics_test_support
  GTest::gtest_main TBB::tbb)
target_compile_definitions(test_mesh PRIVATE QUADRICS_DATA_DIR="${PROJECT_SOURCE_DIR}/scenes/data")
gtest_discover_tests(test_mesh DISCOVERY_TIMEOUT 60)

# Accuracy of the default reconstruction of bunny00 (1M samples) against the mesh: slow.
add_executable(test_accuracy_bunny accuracy/test_accuracy_bunny.cpp)
target_link_libraries(test_accuracy_bunny PRIVATE quadrics_mesh quadrics_reconstruct quadrics_io
  quadric_core GTest::gtest_main TBB::tbb)
target_compile_definitions(test_accuracy_bunny PRIVATE QUADRICS_DATA_DIR="${PROJECT_SOURCE_DIR}/scenes/data")
gtest_discover_tests(test_accuracy_bunny DISCOVERY_TIMEOUT 60 PROPERTIES LABELS slow TIMEOUT 600)
