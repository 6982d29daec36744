# Image files (OpenImageIO), apart from the renderer so that only quadrics-render loads it.
add_library(quadrics_image_io STATIC src/image_io.cpp)
add_library(quadrics::image_io ALIAS quadrics_image_io)
target_include_directories(quadrics_image_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(quadrics_image_io PUBLIC quadrics_renderer quadrics_util
  PRIVATE OpenImageIO::OpenImageIO)
