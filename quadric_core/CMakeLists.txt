# Sources are globbed so several authors can add files without editing a shared list.
file(GLOB QUADRIC_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(quadric_core STATIC ${QUADRIC_CORE_SOURCES})
add_library(quadrics::core ALIAS quadric_core)
target_include_directories(quadric_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(quadric_core PUBLIC Eigen3::Eigen PRIVATE tinyobjloader::tinyobjloader)
