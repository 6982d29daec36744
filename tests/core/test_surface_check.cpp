// core::has_zero_in_box: the exact range of a quadric over its box, so a cut without any surface
// is reported (surface_check.hpp).
#include <gtest/gtest.h>

#include "quadric_core/surface_check.hpp"

namespace quadrics::core {
namespace {

// x^2 + y^2 + z^2 - r^2 in the identity frame, clipped to [lo, hi].
ClippedQuadric sphere_in(double r, const Vec3& lo, const Vec3& hi) {
  ClippedQuadric q;
  q.box = Box3{lo, hi};
  q.kind = CellKind::General;
  q.quadric.c = {1, 0, 0, 0, 1, 0, 0, 1, 0, -r * r};
  return q;
}

TEST(SurfaceCheck, SphereCrossingTheBoxHasAZero) {
  EXPECT_TRUE(has_zero_in_box(sphere_in(1, {-2, -2, -2}, {2, 2, 2})));
  EXPECT_TRUE(has_zero_in_box(sphere_in(1, {0.9, -0.01, -0.01}, {1.1, 0.01, 0.01})));
}

// Every corner positive, the minimum inside (the box's center): found as the interior critical
// point.
TEST(SurfaceCheck, ZeroBetweenPositiveCornersIsFound) {
  EXPECT_TRUE(has_zero_in_box(sphere_in(1, {-0.9, -0.9, -0.9}, {0.9, 0.9, 0.9})));
  // The minimum on a face's interior: a box beside the sphere, touching past its pole.
  EXPECT_TRUE(has_zero_in_box(sphere_in(1, {-0.5, -0.5, 0.99}, {0.5, 0.5, 3})));
  // On an edge's interior.
  EXPECT_TRUE(has_zero_in_box(sphere_in(1, {-0.5, 0.7, 0.7}, {0.5, 3, 3})));
}

TEST(SurfaceCheck, OneSignedBoxesHaveNoZero) {
  EXPECT_FALSE(has_zero_in_box(sphere_in(1, {1.5, 1.5, 1.5}, {2, 2, 2})));           // outside
  EXPECT_FALSE(has_zero_in_box(sphere_in(1, {-0.5, -0.5, -0.5}, {0.5, 0.5, 0.5})));  // inside
  EXPECT_FALSE(has_zero_in_box(sphere_in(1, {-0.5, 0.72, 0.72}, {0.5, 3, 3})));  // past the edge
  // A plane (singular Hessian) beside its box.
  ClippedQuadric plane = sphere_in(1, {0, 0, 0}, {1, 1, 1});
  plane.quadric.c = {0, 0, 0, 0.5, 0, 0, 0, 0, 0, 0.1};  // x + 0.1
  EXPECT_FALSE(has_zero_in_box(plane));
  plane.quadric.c[9] = -0.5;  // x - 0.5
  EXPECT_TRUE(has_zero_in_box(plane));
}

}  // namespace
}  // namespace quadrics::core
