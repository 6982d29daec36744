#include "reconstruct/subdivision.hpp"

#include <algorithm>
#include <vector>

namespace quadrics::reconstruction {
namespace {

const std::vector<float>& coordinate(const io::PointCloud& cloud, int axis) {
  return axis == 0 ? cloud.x : axis == 1 ? cloud.y : cloud.z;
}

SplitPlane spatial_median(const Box3& box) {
  const int axis = box.longest_axis();
  return {axis, box.center(axis)};
}

SplitPlane point_median(const Box3& box, const io::PointCloud& cloud,
                        std::span<const std::uint32_t> points) {
  const SplitPlane fallback = spatial_median(box);
  if (points.size() < 2) return fallback;
  const std::vector<float>& coord = coordinate(cloud, fallback.axis);
  std::vector<float> values(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) values[i] = coord[points[i]];
  const auto middle = values.begin() + std::ptrdiff_t(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  const double position = *middle;
  if (!(position > box.lo[std::size_t(fallback.axis)]) ||
      !(position < box.hi[std::size_t(fallback.axis)]))
    return fallback;
  return {fallback.axis, position};
}

}  // namespace

SplitPlane choose_split(core::SplitRule rule, const Box3& box, const io::PointCloud& cloud,
                        std::span<const std::uint32_t> points) {
  switch (rule) {
    case core::SplitRule::PointMedian:
      return point_median(box, cloud, points);
    case core::SplitRule::Median:
      break;
  }
  return spatial_median(box);
}

std::pair<Box3, Box3> split_box(const Box3& box, const SplitPlane& plane) {
  Box3 low = box, high = box;
  low.hi[std::size_t(plane.axis)] = plane.position;
  high.lo[std::size_t(plane.axis)] = plane.position;
  return {low, high};
}

std::size_t partition_points(const io::PointCloud& cloud, std::span<std::uint32_t> points,
                             const SplitPlane& plane) {
  const std::vector<float>& coord = coordinate(cloud, plane.axis);
  const double position = plane.position;
  auto is_low = [&](std::uint32_t i) { return double(coord[i]) < position; };
  // Spatially sorted clouds are mostly partitioned already: skip the reordering then.
  if (std::is_partitioned(points.begin(), points.end(), is_low))
    return std::size_t(std::partition_point(points.begin(), points.end(), is_low) - points.begin());
  // Stable, so a node's point order (and hence every sum over it) depends only on the input.
  const auto middle = std::stable_partition(points.begin(), points.end(), is_low);
  return std::size_t(middle - points.begin());
}

}  // namespace quadrics::reconstruction
