#pragma once
#include <algorithm>
#include <array>
#include <cmath>

namespace quadrics {

// Axis-aligned box in the model's normalized frame (the unit cube holds the cloud).
struct Box3 {
  std::array<double, 3> lo{0, 0, 0};
  std::array<double, 3> hi{0, 0, 0};

  double extent(int axis) const { return hi[axis] - lo[axis]; }
  double center(int axis) const { return 0.5 * (lo[axis] + hi[axis]); }
  double diagonal() const {
    return std::sqrt(extent(0) * extent(0) + extent(1) * extent(1) + extent(2) * extent(2));
  }
  int longest_axis() const {
    int a = 0;
    for (int i = 1; i < 3; ++i)
      if (extent(i) > extent(a)) a = i;
    return a;
  }
  bool contains(const std::array<double, 3>& p) const {
    for (int i = 0; i < 3; ++i)
      if (p[i] < lo[i] || p[i] > hi[i]) return false;
    return true;
  }
  bool contains(const Box3& b) const {
    for (int i = 0; i < 3; ++i)
      if (b.lo[i] < lo[i] || b.hi[i] > hi[i]) return false;
    return true;
  }
};

}  // namespace quadrics
