file(GLOB RENDERER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(quadrics_renderer STATIC ${RENDERER_SOURCES})
add_library(quadrics::renderer ALIAS quadrics_renderer)
target_include_directories(quadrics_renderer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(quadrics_renderer PUBLIC embree_quadrics quadric_core quadrics_io quadrics_util TBB::tbb
  PRIVATE nlohmann_json::nlohmann_json)
