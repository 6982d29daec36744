file(GLOB CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
# render, compare and view read and write images (OpenImageIO): they live in the helper executable
# quadrics-render beside `quadrics`, which does not link OpenImageIO (src/helper_command.cpp).
set(CLI_IMAGE_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/src/render_main.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/render_command.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/compare_command.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/view_command.cpp)
list(REMOVE_ITEM CLI_SOURCES ${CLI_IMAGE_SOURCES})
add_executable(quadrics ${CLI_SOURCES})
target_link_libraries(quadrics PRIVATE quadrics_reconstruct quadrics_mesh quadrics_renderer embree_quadrics
  quadric_core CLI11::CLI11 TBB::tbb)
add_executable(quadrics-render ${CLI_IMAGE_SOURCES})
target_link_libraries(quadrics-render PRIVATE quadrics_viewer quadrics_image_io quadrics_renderer embree_quadrics quadric_core CLI11::CLI11
  TBB::tbb)
# `quadrics --version` and the first line of `quadrics --help`: the project's version.
target_compile_definitions(quadrics PRIVATE QUADRICS_VERSION="${PROJECT_VERSION}")
# Building `quadrics` builds a whole CLI, render included.
add_dependencies(quadrics quadrics-render)

if(QUADRICS_BUILD_TESTS)
  # This directory is added before the top level's enable_testing().
  enable_testing()
  add_test(NAME cli_no_openimageio
    COMMAND ${CMAKE_COMMAND} -D QUADRICS=$<TARGET_FILE:quadrics> -D HELPER=$<TARGET_FILE:quadrics-render>
      -P ${CMAKE_CURRENT_SOURCE_DIR}/tests/no_openimageio.cmake)
  add_test(NAME cli_helper_commands
    COMMAND ${CMAKE_COMMAND} -D QUADRICS=$<TARGET_FILE:quadrics> -D HELPER=$<TARGET_FILE:quadrics-render>
      -D WORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/helper_test -P ${CMAKE_CURRENT_SOURCE_DIR}/tests/helper_commands.cmake)
endif()
