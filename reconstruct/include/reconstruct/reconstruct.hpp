#pragma once
#include <cstddef>

#include "io/point_cloud.hpp"
#include "quadric_core/model.hpp"

namespace quadrics::reconstruction {

// What the thesis's result tables report, plus what a user needs to judge a run.
struct ReconstructStats {
  std::size_t points = 0;
  std::size_t nodes = 0;
  std::size_t leaves = 0;  // non-empty leaves (= functions)
  std::size_t general = 0;
  std::size_t bivariate = 0;
  std::size_t edge = 0;    // sharp-feature leaves of two sheets (features.hpp)
  std::size_t corner = 0;  // of three or four
  std::size_t empty_leaves = 0;
  std::size_t leaves_at_max_depth = 0;  // leaves that stopped on depth, not on error
  // Leaves over the error with fewer than 8 points, down to the point spacing (or one point).
  std::size_t leaves_few_points = 0;
  // Would-be leaves whose surface strayed from the points (the two-sided error).
  std::size_t rejected_fits = 0;
  // Leaves over the error with nothing but noise left to fit (the noise floor, README).
  std::size_t noise_floor_leaves = 0;
  double noise = 0;  // the floor's noise level (estimate_noise, or options.noise), of the diagonal
  std::size_t depth_reached = 0;
  double max_leaf_error = 0;  // largest leaf error, as a fraction of the diagonal
  double seconds = 0;
  std::size_t peak_memory_bytes = 0;
};

// Fits the adaptive kD-tree of clipped quadrics to an oriented cloud (normals required).
// The cloud is taken by value so callers can move it in: it is normalized in place into the
// unit cube (points stored once). Parallel with TBB (the caller limits threads with
// tbb::global_control); the result is bit-identical for any thread count.
//
// Policies (see the README):
// - A node is split while its error exceeds options.error * diagonal, its depth is below
//   max_depth and it holds at least 2 points. A node without points is Empty (no surface).
// - A leaf's error is two-sided: its surface near its box must lie near the points and keep
//   their side (README, "Two-sided error"); a node failing only that splits even with one
//   point, and a general fit failing it falls back to the bivariate one where that passes.
// - The support of a cell is grown (x1.5) until it holds min_points points, or the whole cloud;
//   so a cell with too few points, or a tiny cloud, is fitted from its nearest points anyway.
// - Supports of more than a few thousand points are gathered from a nested deterministic
//   subsample of the cloud (the fit only); every node's error is measured on all its points.
// - General quadric when the support has more than min_points points and its normals span 90
//   degrees or more; bivariate otherwise, and also when no MPU auxiliary point survives the
//   sign test. Degenerate systems (collinear, coincident points) get the minimum-norm solution.
// - Sharp features: a node over the error whose support's normals form two to four tight groups
//   more than options.sharp_angle apart takes an edge or corner function (features.hpp) when
//   it fits the node's points better than the smooth fit.
// Throws std::runtime_error for an empty cloud, a cloud without normals, non-finite values or
// invalid options.
core::Model reconstruct(io::PointCloud cloud, const core::ReconstructOptions& options,
                        ReconstructStats* stats = nullptr, bool show_progress = false);

// Throws std::runtime_error naming the offending option.
void validate(const core::ReconstructOptions& options);

}  // namespace quadrics::reconstruction
