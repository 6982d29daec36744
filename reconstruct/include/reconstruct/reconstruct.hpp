#pragma once
#include <cstddef>

#include "quadric_core/model.hpp"
#include "reconstruct/point_cloud.hpp"

namespace quadrics {

// What the thesis's result tables report, plus what a user needs to judge a run.
struct ReconstructStats {
  std::size_t points = 0;
  std::size_t nodes = 0;
  std::size_t leaves = 0;          // non-empty leaves (= functions)
  std::size_t general = 0;
  std::size_t bivariate = 0;
  std::size_t empty_leaves = 0;
  std::size_t leaves_at_max_depth = 0;  // leaves that stopped on depth, not on error
  std::size_t depth_reached = 0;
  double seconds = 0;
  std::size_t peak_memory_bytes = 0;
};

// Fits the adaptive kD-tree of clipped quadrics to an oriented cloud (normals required).
// The cloud is taken by value so callers can move it in: it is normalized in place into the
// unit cube (points stored once). Parallel with TBB (the caller limits threads with
// tbb::global_control); the result is bit-identical for any thread count.
Model reconstruct(PointCloud cloud, const ReconstructOptions& options,
                  ReconstructStats* stats = nullptr, bool show_progress = false);

}  // namespace quadrics
