# tests/util: the error type, text conversions and the progress bar.
file(GLOB UTIL_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(test_util ${UTIL_TEST_SOURCES})
target_link_libraries(test_util PRIVATE quadrics_util GTest::gtest_main)
gtest_discover_tests(test_util DISCOVERY_TIMEOUT 60)
