#include "quadric_core/surface_check.hpp"

#include <Eigen/Dense>
#include <algorithm>

namespace quadrics::core {

// F(x) = x^T A x + 2 b^T x + j in local coordinates. Its extremes over a box lie at critical
// points of F restricted to the box's interior, a face, an edge or a corner: each axis is held
// at lo, at hi or left free (27 cases), and the free axes solve A_ff x_f = -(b_f + A_fx x_x).
// A singular system has a line of equal values through any critical point, which reaches a
// lower-dimensional case, so skipping it loses no extreme.
namespace {

struct Range {
  double min = INFINITY, max = -INFINITY;
};

// The exact range of the quadric over the local box [lo, hi].
Range range_in_box(const Quadric& q, const Vec3& lo, const Vec3& hi) {
  const auto& c = q.c;
  Eigen::Matrix3d a;
  a << c[0], c[1], c[2], c[1], c[4], c[5], c[2], c[5], c[7];
  const Eigen::Vector3d b(c[3], c[6], c[8]);
  double min = INFINITY, max = -INFINITY;
  for (int code = 0; code < 27; ++code) {
    int state[3], free_axes[3], free_count = 0;
    for (int axis = 0, rest = code; axis < 3; ++axis, rest /= 3) {
      state[axis] = rest % 3;  // 0: lo, 1: hi, 2: free
      if (state[axis] == 2) free_axes[free_count++] = axis;
    }
    Eigen::Vector3d x;
    for (int axis = 0; axis < 3; ++axis) x[axis] = state[axis] == 1 ? hi[axis] : lo[axis];
    if (free_count > 0) {
      Eigen::MatrixXd m(free_count, free_count);
      Eigen::VectorXd rhs(free_count);
      for (int i = 0; i < free_count; ++i) {
        rhs[i] = -b[free_axes[i]];
        for (int axis = 0; axis < 3; ++axis)
          if (state[axis] != 2) rhs[i] -= a(free_axes[i], axis) * x[axis];
        for (int j = 0; j < free_count; ++j) m(i, j) = a(free_axes[i], free_axes[j]);
      }
      const Eigen::FullPivLU<Eigen::MatrixXd> lu(m);
      if (!lu.isInvertible()) continue;
      const Eigen::VectorXd solution = lu.solve(rhs);
      bool inside = true;
      for (int i = 0; i < free_count; ++i) {
        const int axis = free_axes[i];
        inside &= solution[i] >= lo[axis] && solution[i] <= hi[axis];
        x[axis] = solution[i];
      }
      if (!inside) continue;
    }
    const double f = q.eval(x[0], x[1], x[2]);
    min = std::min(min, f), max = std::max(max, f);
  }
  return {min, max};
}

}  // namespace

// A feature cell's range is bounded by combining its sheets' ranges (max and min are monotone),
// which can only widen it: a cell is never called empty when it is not.
bool has_zero_in_box(const ClippedQuadric& q) {
  const Vec3 lo = q.frame.to_local(q.box.lo), hi = q.frame.to_local(q.box.hi);
  double mins[kMaxSheets] = {}, maxes[kMaxSheets] = {};
  for (int s = 0; s < q.sheet_count; ++s) {
    const Range r = range_in_box(q.sheet(s), lo, hi);
    mins[s] = r.min, maxes[s] = r.max;
  }
  return q.combine(mins) <= 0 && q.combine(maxes) >= 0;
}

bool any_cell_has_surface(std::span<const LeafCell> cells) {
  return std::any_of(cells.begin(), cells.end(),
                     [](const LeafCell& cell) { return has_zero_in_box(cell.surface); });
}

}  // namespace quadrics::core
