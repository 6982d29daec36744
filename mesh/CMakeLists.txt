# Triangle meshes as results and references: the polygonizer (marching tetrahedra of clipped
# quadrics) with mesh topology, area-uniform sampling of a mesh into a cloud, and exact
# point-to-mesh distances (Embree point queries prune).
quadrics_add_library(quadrics_mesh quadrics::mesh)
target_link_libraries(quadrics_mesh PUBLIC quadric_core quadrics_io embree PRIVATE TBB::tbb)
