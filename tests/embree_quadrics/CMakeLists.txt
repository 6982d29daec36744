# tests/embree_quadrics, the Embree plugin: plugin vs the kD-tree reference tracer on the
# analytic models of tests/support, packet widths, filters, instancing, mixed scenes, and a
# build of the example against the installed package.
file(GLOB PLUGIN_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(test_embree_quadrics ${PLUGIN_TEST_SOURCES})
target_link_libraries(test_embree_quadrics PRIVATE embree_quadrics quadric_core quadrics_test_support
  GTest::gtest_main)
target_compile_definitions(test_embree_quadrics PRIVATE QUADRICS_DATA_DIR="${PROJECT_SOURCE_DIR}/scenes/data")
gtest_discover_tests(test_embree_quadrics DISCOVERY_TIMEOUT 60)

# The example built against the installed package (a separate CMake project). A sphere model
# written by the test executable is its input.
set(PLUGIN_EXAMPLE_MODEL ${CMAKE_CURRENT_BINARY_DIR}/example_sphere.qsm)
add_test(NAME plugin_write_example_model
  COMMAND test_embree_quadrics --gtest_filter=ExampleModel.WriteSphere)
set_tests_properties(plugin_write_example_model PROPERTIES
  ENVIRONMENT QUADRICS_EXAMPLE_MODEL=${PLUGIN_EXAMPLE_MODEL}
  FIXTURES_SETUP plugin_example_model)
set(PLUGIN_EXTRA_FLAGS "")
if(QUADRICS_SANITIZE)
  set(PLUGIN_EXTRA_FLAGS "-fsanitize=address,undefined")
endif()
add_test(NAME plugin_example_against_installed_package
  COMMAND ${CMAKE_COMMAND} -D BUILD_DIR=${PROJECT_BINARY_DIR}
    -D WORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_test -D MODEL=${PLUGIN_EXAMPLE_MODEL}
    -D CXX_COMPILER=${CMAKE_CXX_COMPILER} -D EXTRA_FLAGS=${PLUGIN_EXTRA_FLAGS}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/install_test.cmake)
set_tests_properties(plugin_example_against_installed_package PROPERTIES
  FIXTURES_REQUIRED plugin_example_model LABELS slow TIMEOUT 300)

# The reconstructed bunny (reconstruction + 2 x 512^2 rays through both tracers): slow.
add_executable(test_embree_quadrics_bunny bunny/test_bunny.cpp)
target_link_libraries(test_embree_quadrics_bunny PRIVATE embree_quadrics quadrics_mesh quadrics_reconstruct quadric_core
  GTest::gtest_main)
target_compile_definitions(test_embree_quadrics_bunny PRIVATE QUADRICS_DATA_DIR="${PROJECT_SOURCE_DIR}/scenes/data")
gtest_discover_tests(test_embree_quadrics_bunny DISCOVERY_TIMEOUT 60 PROPERTIES LABELS slow TIMEOUT 600)
