#pragma once
// The real roots of a scalar quadratic, written once for every caller outside the ray kernels
// (which solve theirs over lanes, in intersect.hpp).
#include <cmath>
#include <utility>

namespace quadrics::core {

// The real roots of c0 + c1 x + c2 x^2, ascending: 2, 1 (c2 == 0 with c1 != 0; or q == 0, a
// double root at 0) or 0 (no real root, or no x at all). The stable form: with
// q = -(c1 + sign(c1) sqrt(c1^2 - 4 c2 c0)) / 2 the roots are q / c2 and c0 / q, neither losing
// digits to cancellation, and a tiny c2 leaves c0 / q the linear root.
inline int quadratic_roots(double c0, double c1, double c2, double x[2]) {
  if (c2 == 0) {
    if (c1 == 0) return 0;
    x[0] = -c0 / c1;
    return 1;
  }
  const double discriminant = c1 * c1 - 4 * c2 * c0;
  if (!(discriminant >= 0)) return 0;
  const double q = -0.5 * (c1 + std::copysign(std::sqrt(discriminant), c1));
  x[0] = q / c2;
  if (q == 0) return 1;
  x[1] = c0 / q;
  if (x[1] < x[0]) std::swap(x[0], x[1]);
  return 2;
}

}  // namespace quadrics::core
