quadrics_add_library(quadrics_renderer quadrics::renderer)
target_link_libraries(quadrics_renderer PUBLIC embree_quadrics quadric_core quadrics_io quadrics_util TBB::tbb
  PRIVATE nlohmann_json::nlohmann_json)
