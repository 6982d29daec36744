# Files in and out: PLY (hand-written: the fast path for 5M-point clouds), OFF/PLY/OBJ meshes
# (OBJ through tinyobjloader), point clouds (PLY, XYZ, OFF) and the file buffer they share.
quadrics_add_library(quadrics_io quadrics::io)
target_link_libraries(quadrics_io PUBLIC quadric_core quadrics_util
  PRIVATE tinyobjloader::tinyobjloader)
