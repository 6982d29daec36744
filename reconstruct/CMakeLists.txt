file(GLOB RECONSTRUCT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(quadrics_reconstruct STATIC ${RECONSTRUCT_SOURCES})
add_library(quadrics::reconstruct ALIAS quadrics_reconstruct)
target_include_directories(quadrics_reconstruct PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(quadrics_reconstruct PUBLIC quadric_core quadrics_io TBB::tbb
  PRIVATE nanoflann::nanoflann)
