#pragma once
#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>

#include "io/point_cloud.hpp"
#include "quadric_core/model.hpp"
#include "quadric_core/vecmath.hpp"

namespace quadrics::reconstruction {

// An axis-aligned splitting plane of a kD-tree cell.
struct SplitPlane {
  int axis = 0;
  double position = 0;
};

// The plane splitting `box`, whose points are `points` (indices into `cloud`), by `rule`:
// - Median: the spatial median of the box's longest axis (the thesis).
// - PointMedian: the median of the points' coordinates along the box's longest axis, which
//   balances the points between the children; it falls back to the spatial median when the
//   median lies on the box's boundary (all points on one face), so both children shrink.
SplitPlane choose_split(core::SplitRule rule, const Box3& box, const io::PointCloud& cloud,
                        std::span<const std::uint32_t> points);

// The two child boxes on either side of the plane (low side first).
std::pair<Box3, Box3> split_box(const Box3& box, const SplitPlane& plane);

// Reorders `points` in place so those with coordinate < plane.position come first; returns
// how many do. Points on the plane go to the high child. Deterministic for a given input order.
std::size_t partition_points(const io::PointCloud& cloud, std::span<std::uint32_t> points,
                             const SplitPlane& plane);

}  // namespace quadrics::reconstruction
