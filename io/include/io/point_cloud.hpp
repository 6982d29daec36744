#pragma once
#include <array>
#include <cstddef>
#include <vector>

#include "quadric_core/vecmath.hpp"

namespace quadrics::io {

// Points stored once, structure-of-arrays floats (5M points = 120 MB with normals).
struct PointCloud {
  std::vector<float> x, y, z;
  std::vector<float> nx, ny, nz;  // empty when the cloud has no normals

  std::size_t size() const { return x.size(); }
  bool empty() const { return x.empty(); }
  bool has_normals() const { return !nx.empty(); }
  Vec3 point(std::size_t i) const { return {x[i], y[i], z[i]}; }
  Vec3 normal(std::size_t i) const { return {nx[i], ny[i], nz[i]}; }
  void reserve(std::size_t n, bool normals) {
    x.reserve(n), y.reserve(n), z.reserve(n);
    if (normals) nx.reserve(n), ny.reserve(n), nz.reserve(n);
  }
};

}  // namespace quadrics::io
