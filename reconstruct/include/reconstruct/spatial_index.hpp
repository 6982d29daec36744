#pragma once
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "io/point_cloud.hpp"

namespace quadrics::reconstruction {

// A static kd-tree (nanoflann) over a cloud's points, for radius and k-nearest queries.
// Keeps its own copy of the coordinates (12 bytes a point, in tree order for cache locality).
// Queries are const and thread-safe; results are deterministic (ties broken by point index).
// Distances are squared, computed in float from the float-rounded query point; "within" is
// inclusive. Every cloud index once, along a Morton (Z-order) curve of the bounding box; ties by
// index. Renumbering a cloud in this order puts spatial neighbours near each other in memory.
std::vector<std::uint32_t> morton_order(const io::PointCloud& cloud);

class PointIndex {
 public:
  explicit PointIndex(const io::PointCloud& cloud);
  ~PointIndex();
  PointIndex(PointIndex&&) noexcept;
  PointIndex& operator=(PointIndex&&) noexcept;

  std::size_t size() const;
  // Every cloud index once, in the tree's leaf order: neighbours in space are neighbours in
  // this list, so batch queries issued in this order stay in cache.
  const std::vector<std::uint32_t>& locality_order() const;

  // Indices of the points within `radius` of `center`, ascending by index.
  void within_radius(const Vec3& center, double radius, std::vector<std::uint32_t>& out) const;
  // The k nearest points (fewer if the cloud is smaller), ascending by distance, then index.
  void nearest(const Vec3& center, std::size_t k, std::vector<std::uint32_t>& indices,
               std::vector<float>& squared_distances) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace quadrics::reconstruction
