# tests/renderer: scene parser, compare, and renders of the analytic unit-sphere model
# (tests/support).
add_executable(test_renderer test_scene_parser.cpp test_compare.cpp test_render_sphere.cpp
  test_render_frame.cpp
  test_world.cpp)
target_link_libraries(test_renderer PRIVATE quadrics_renderer quadrics_test_support GTest::gtest_main)
target_compile_definitions(test_renderer PRIVATE QUADRICS_DATA_DIR="${PROJECT_SOURCE_DIR}/scenes/data"
  QUADRICS_SCENES_DIR="${PROJECT_SOURCE_DIR}/scenes")
gtest_discover_tests(test_renderer DISCOVERY_TIMEOUT 60)

# The bunny reconstructed from 1M samples vs its mesh, 6 views (~40 s: reconstruction).
add_executable(test_renderer_bunny test_bunny_views.cpp)
target_link_libraries(test_renderer_bunny PRIVATE quadrics_image_io quadrics_renderer quadrics_mesh quadrics_reconstruct GTest::gtest_main)
target_compile_definitions(test_renderer_bunny PRIVATE QUADRICS_DATA_DIR="${PROJECT_SOURCE_DIR}/scenes/data")
gtest_discover_tests(test_renderer_bunny DISCOVERY_TIMEOUT 60 PROPERTIES LABELS slow TIMEOUT 900)
