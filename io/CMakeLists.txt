# Files in and out: PLY (hand-written: the fast path for 5M-point clouds), OFF/PLY/OBJ meshes
# (OBJ through tinyobjloader), point clouds (PLY, XYZ, OFF) and the file buffer they share.
file(GLOB IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(quadrics_io STATIC ${IO_SOURCES})
add_library(quadrics::io ALIAS quadrics_io)
target_include_directories(quadrics_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(quadrics_io PUBLIC quadric_core quadrics_util
  PRIVATE tinyobjloader::tinyobjloader)
