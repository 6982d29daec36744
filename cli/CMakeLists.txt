file(GLOB CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_executable(quadrics ${CLI_SOURCES})
target_link_libraries(quadrics PRIVATE quadrics_reconstruct quadrics_renderer embree_quadrics
  quadric_core CLI11::CLI11 TBB::tbb)
