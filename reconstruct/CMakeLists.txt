quadrics_add_library(quadrics_reconstruct quadrics::reconstruct)
target_link_libraries(quadrics_reconstruct PUBLIC quadric_core quadrics_io TBB::tbb
  PRIVATE nanoflann::nanoflann)
