# tests/viewer: one test file per viewer source (window.cpp, which needs a display, is covered by
# the CLI's Xvfb test, tests/cli/view_xvfb.sh).
add_executable(test_viewer test_keys.cpp test_camera_control.cpp test_script.cpp test_session.cpp)
target_link_libraries(test_viewer PRIVATE quadrics_viewer quadrics_test_support GTest::gtest_main)
gtest_discover_tests(test_viewer DISCOVERY_TIMEOUT 60)
