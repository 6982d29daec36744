#pragma once
#include <optional>

#include "quadric_core/leaf_cell.hpp"
#include "quadric_core/ray.hpp"

namespace quadrics {

struct QuadricHit {
  double t = 0;
  // Gradient of F at the hit in model (normalized) coordinates, not normalized, oriented as
  // F's gradient (not flipped toward the ray).
  std::array<double, 3> gradient{0, 0, 0};
  // Hit position inside the cell box mapped to [0,1]^3 (documented as the hit's u, v: the two
  // box coordinates across the box's largest gradient component).
  double u = 0, v = 0;
};

// Nearest intersection of the ray (model normalized coordinates) with the cell's clipped
// quadric with t in [tnear, tfar]. See intersect.cpp for the tolerance at box faces.
std::optional<QuadricHit> intersect_clipped(const LeafCell& cell, const Ray& ray, double tnear,
                                            double tfar);

}  // namespace quadrics
