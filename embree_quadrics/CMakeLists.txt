file(GLOB EMBREE_QUADRICS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(embree_quadrics STATIC ${EMBREE_QUADRICS_SOURCES})
add_library(embree_quadrics::embree_quadrics ALIAS embree_quadrics)
target_include_directories(embree_quadrics PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(embree_quadrics PUBLIC quadric_core embree)
