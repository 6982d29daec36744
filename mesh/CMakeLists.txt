# Triangle meshes as results and references: the polygonizer (marching tetrahedra of clipped
# quadrics) with mesh topology, area-uniform sampling of a mesh into a cloud, and exact
# point-to-mesh distances (Embree point queries prune).
file(GLOB MESH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(quadrics_mesh STATIC ${MESH_SOURCES})
add_library(quadrics::mesh ALIAS quadrics_mesh)
target_include_directories(quadrics_mesh PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(quadrics_mesh PUBLIC quadric_core quadrics_io embree PRIVATE TBB::tbb)
