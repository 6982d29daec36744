# tests/core: the intersection kernel, the .qsm model file and cuts, the blended surface.
file(GLOB CORE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(test_core ${CORE_TEST_SOURCES})
target_link_libraries(test_core PRIVATE quadric_core quadrics_test_support GTest::gtest_main)
target_compile_definitions(test_core PRIVATE QUADRICS_DATA_DIR="${PROJECT_SOURCE_DIR}/scenes/data"
  QUADRICS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(test_core DISCOVERY_TIMEOUT 60)
add_test(NAME PacketKernelObjects COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check_packet_objects.sh
  "$<TARGET_OBJECTS:quadric_core>")
