#pragma once
#include <cmath>

#include "quadric_core/model.hpp"

namespace quadrics::reconstruction {

// Compactly supported distance-weight kernels theta(r) on r < R (thesis 4.1.3). They weight the
// support points of a cell's least-squares fit by their distance r to the cell center.

// Linear, C0: 1 - r/R.
inline double linear_weight(double r, double R) { return r < R ? 1.0 - r / R : 0.0; }

// Quadratic B-spline, C1: (3/4)(1 - 3 (r/R)^2) on [0, R/3), (9/8)(1 - r/R)^2 on [R/3, R).
// Both pieces are 1/2 with slope -3/(2R) at R/3, and the outer piece reaches 0 with slope 0.
inline double bspline_weight(double r, double R) {
  const double t = r / R;
  if (t < 1.0 / 3.0) return 0.75 * (1.0 - 3.0 * t * t);
  if (t < 1.0) return 1.125 * (1.0 - t) * (1.0 - t);
  return 0.0;
}

// Gaussian exp(-r^2/h^2) truncated at R, with feature size h = R/2 (so the truncation step at R
// is exp(-4) ~ 0.018 of the peak).
inline double gaussian_weight(double r, double R) {
  if (r >= R) return 0.0;
  const double h = 0.5 * R;
  return std::exp(-(r * r) / (h * h));
}

// Epanechnikov, C0 at R: 1 - (r/R)^2. Flatter than the B-spline inside the support, so more of
// its points count: the noisy regime's kernel (reconstruct.cpp), where averaging the noise
// matters more than a smooth fall-off.
inline double epanechnikov_weight(double r, double R) {
  if (r >= R) return 0.0;
  const double t = r / R;
  return 1.0 - t * t;
}

inline double kernel_weight(core::WeightKernel kernel, double r, double R) {
  switch (kernel) {
    case core::WeightKernel::Epanechnikov:
      return epanechnikov_weight(r, R);
    case core::WeightKernel::Linear:
      return linear_weight(r, R);
    case core::WeightKernel::Gaussian:
      return gaussian_weight(r, R);
    case core::WeightKernel::BSpline:
      break;
  }
  return bspline_weight(r, R);
}

}  // namespace quadrics::reconstruction
