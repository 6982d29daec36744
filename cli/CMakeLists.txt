file(GLOB CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
# render and compare read and write images (OpenImageIO): they live in the helper executable
# quadrics-render beside `quadrics`, which does not link OpenImageIO (src/helper_command.cpp).
set(CLI_IMAGE_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/src/render_main.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/render_command.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/compare_command.cpp)
list(REMOVE_ITEM CLI_SOURCES ${CLI_IMAGE_SOURCES})
add_executable(quadrics ${CLI_SOURCES})
target_link_libraries(quadrics PRIVATE quadrics_reconstruct quadrics_renderer_noimage embree_quadrics
  quadric_core CLI11::CLI11 TBB::tbb)
add_executable(quadrics-render ${CLI_IMAGE_SOURCES})
target_link_libraries(quadrics-render PRIVATE quadrics_renderer embree_quadrics quadric_core CLI11::CLI11
  TBB::tbb)
# Building `quadrics` builds a whole CLI, render included.
add_dependencies(quadrics quadrics-render)

