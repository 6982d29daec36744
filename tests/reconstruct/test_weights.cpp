#include <gtest/gtest.h>

#include <cmath>

#include "reconstruct/weights.hpp"

namespace quadrics {
namespace {

constexpr double R = 0.8;

double slope(core::WeightKernel k, double r, double side) {  // one-sided derivative, side = +-1
  const double h = 1e-7;
  return side *
         (reconstruction::kernel_weight(k, r + side * h, R) -
          reconstruction::kernel_weight(k, r, R)) /
         h;
}

TEST(Weights, MatchFormulas) {
  for (double r : {0.0, 0.1, 0.2, 0.3, 0.5, 0.7, 0.79}) {
    const double t = r / R;
    EXPECT_DOUBLE_EQ(reconstruction::kernel_weight(core::WeightKernel::Linear, r, R), 1 - t);
    const double bspline = t < 1.0 / 3 ? 0.75 * (1 - 3 * t * t) : 1.125 * (1 - t) * (1 - t);
    EXPECT_DOUBLE_EQ(reconstruction::kernel_weight(core::WeightKernel::BSpline, r, R), bspline);
    EXPECT_DOUBLE_EQ(reconstruction::kernel_weight(core::WeightKernel::Gaussian, r, R),
                     std::exp(-r * r / (0.25 * R * R)));
    EXPECT_DOUBLE_EQ(reconstruction::kernel_weight(core::WeightKernel::Epanechnikov, r, R),
                     1 - t * t);
  }
  for (auto k : {core::WeightKernel::Linear, core::WeightKernel::BSpline,
                 core::WeightKernel::Gaussian, core::WeightKernel::Epanechnikov}) {
    EXPECT_EQ(reconstruction::kernel_weight(k, R, R), 0.0);
    EXPECT_EQ(reconstruction::kernel_weight(k, 2 * R, R), 0.0);
  }
}

TEST(Weights, BSplineIsC1AtTheJoinsAndAtTheSupportBoundary) {
  const double join = R / 3;
  const double below = reconstruction::bspline_weight(join - 1e-12, R),
               above = reconstruction::bspline_weight(join, R);
  EXPECT_NEAR(below, 0.5, 1e-9);
  EXPECT_NEAR(above, 0.5, 1e-12);
  EXPECT_NEAR(slope(core::WeightKernel::BSpline, join, -1), -1.5 / R, 1e-5);
  EXPECT_NEAR(slope(core::WeightKernel::BSpline, join, +1), -1.5 / R, 1e-5);
  // At R the outer piece reaches 0 with zero slope, matching the zero outside.
  EXPECT_NEAR(reconstruction::bspline_weight(R - 1e-9, R), 0.0, 1e-15);
  EXPECT_NEAR(slope(core::WeightKernel::BSpline, R, -1), 0.0, 1e-5);
  // Smooth at the center (even function).
  EXPECT_NEAR(slope(core::WeightKernel::BSpline, 0, +1), 0.0, 1e-5);
}

TEST(Weights, LinearIsC0AndMonotone) {
  EXPECT_NEAR(reconstruction::linear_weight(R - 1e-12, R), 0.0, 1e-10);
  double previous = 2;
  for (double r = 0; r < R; r += R / 64) {
    const double w = reconstruction::linear_weight(r, R);
    EXPECT_LT(w, previous);
    previous = w;
  }
  EXPECT_NEAR(slope(core::WeightKernel::Linear, 0.3, -1), -1 / R, 1e-6);
}

}  // namespace
}  // namespace quadrics
