# tests/io: PLY, XYZ and OFF point clouds, the PLY parser, and mesh files.
file(GLOB IO_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(test_io ${IO_TEST_SOURCES})
target_link_libraries(test_io PRIVATE quadrics_io quadrics_test_support GTest::gtest_main)
target_compile_definitions(test_io PRIVATE QUADRICS_DATA_DIR="${PROJECT_SOURCE_DIR}/scenes/data")
gtest_discover_tests(test_io DISCOVERY_TIMEOUT 60)
