# quadrics_viewer: `quadrics view`'s session (camera control, progressive refinement, levels,
# keys, scripts) over the renderer library, and its GLFW window (src/window.cpp, the only code
# that touches GLFW or OpenGL). No image files: screenshots go through a writer the caller
# passes in (quadrics-render gives image_io's), so the viewer does not link OpenImageIO.
find_package(glfw3 3.3 REQUIRED)
find_package(OpenGL REQUIRED)
quadrics_add_library(quadrics_viewer quadrics::viewer)
target_link_libraries(quadrics_viewer PUBLIC quadrics_renderer quadrics_util
  PRIVATE glfw OpenGL::GL TBB::tbb)
