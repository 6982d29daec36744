file(GLOB RENDERER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
# image_io.cpp is the one source that uses OpenImageIO. The rest is compiled once and archived
# twice: quadrics_renderer (everything, OpenImageIO linked privately) and
# quadrics_renderer_noimage (no image I/O, no OpenImageIO) for `quadrics`, which must not load
# OpenImageIO's ~250 shared libraries at start (see cli/src/helper_command.cpp). Code in
# quadrics_renderer_noimage that needs image_io.cpp (render.cpp: Framebuffer) fails to link
# there rather than pulling OpenImageIO back in.
list(REMOVE_ITEM RENDERER_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/src/image_io.cpp)
add_library(quadrics_renderer_objects OBJECT ${RENDERER_SOURCES})
add_library(quadrics_renderer STATIC src/image_io.cpp $<TARGET_OBJECTS:quadrics_renderer_objects>)
add_library(quadrics_renderer_noimage STATIC $<TARGET_OBJECTS:quadrics_renderer_objects>)
add_library(quadrics::renderer ALIAS quadrics_renderer)
foreach(lib quadrics_renderer_objects quadrics_renderer quadrics_renderer_noimage)
  target_include_directories(${lib} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(${lib} PUBLIC embree_quadrics quadric_core TBB::tbb
    PRIVATE nlohmann_json::nlohmann_json)
endforeach()
target_link_libraries(quadrics_renderer PRIVATE OpenImageIO::OpenImageIO)
