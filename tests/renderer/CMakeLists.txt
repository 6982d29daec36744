# Renderer tests: scene parser, image files, compare, and renders of an analytic sphere model.
add_executable(test_renderer test_scene_parser.cpp test_image_io.cpp test_compare.cpp test_render_sphere.cpp)
target_link_libraries(test_renderer PRIVATE quadrics_renderer GTest::gtest_main)
target_compile_definitions(test_renderer PRIVATE QUADRICS_DATA_DIR="${PROJECT_SOURCE_DIR}/scenes/data"
  QUADRICS_SCENES_DIR="${PROJECT_SOURCE_DIR}/scenes")
gtest_discover_tests(test_renderer DISCOVERY_TIMEOUT 60)
