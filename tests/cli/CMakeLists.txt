# CLI smoke tests: run the built `quadrics` executable for every subcommand, each test in its
# own temporary directory, and check exit status, messages and output files.
add_executable(test_cli test_cli.cpp)
target_link_libraries(test_cli PRIVATE GTest::gtest_main)
target_compile_definitions(test_cli PRIVATE QUADRICS_CLI="$<TARGET_FILE:quadrics>"
  QUADRICS_DATA_DIR="${PROJECT_SOURCE_DIR}/scenes/data")
# The tests run the binary, so it must be built (and rebuilt) first.
add_dependencies(test_cli quadrics)
# ctest names: cli.<Subcommand>.<Check> (`ctest -R cli`). NO_PRETTY_VALUES: parameterized tests
# are named by case already; the pretty form would append the parameter's raw bytes.
gtest_discover_tests(test_cli DISCOVERY_TIMEOUT 60 TEST_PREFIX cli. NO_PRETTY_VALUES
  PROPERTIES LABELS cli TIMEOUT 120)
# The viewer's window under Xvfb and Mesa's software GL (skipped, exit 77, without xvfb-run).
add_test(NAME cli_view_xvfb COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/view_xvfb.sh $<TARGET_FILE:quadrics>
  ${CMAKE_CURRENT_BINARY_DIR}/view_xvfb ${PROJECT_SOURCE_DIR}/scenes/data/meshes/bunny00.off)
set_tests_properties(cli_view_xvfb PROPERTIES LABELS cli SKIP_RETURN_CODE 77 TIMEOUT 120)
