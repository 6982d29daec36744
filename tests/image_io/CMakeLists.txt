# tests/image_io: PNG, JPEG and EXR files through OpenImageIO.
add_executable(test_image_io test_image_io.cpp)
target_link_libraries(test_image_io PRIVATE quadrics_image_io quadrics_renderer GTest::gtest_main)
gtest_discover_tests(test_image_io DISCOVERY_TIMEOUT 60)
