// Conservative signs over boxes (box_sign.hpp): a strict sign is never wrong (against dense
// samples of random quadrics), and is found where the surface is far; the blend's sign on the
// jittered sphere's cells.
#include <gtest/gtest.h>

#include <random>

#include "quadric_core/box_sign.hpp"
#include "quadric_core/cell_set.hpp"
#include "test_support/analytic_models.hpp"

namespace quadrics::core {
namespace {

TEST(BoxSign, StrictSignIsNeverContradictedBySamples) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  int strict = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    ClippedQuadric q;
    q.kind = CellKind::General;
    for (double& c : q.quadric.c) c = u(rng);
    q.frame.center = {0.1 * u(rng), 0.1 * u(rng), 0.1 * u(rng)};
    q.frame.inv_scale = 1 + 0.5 * u(rng);
    Vec3 lo, hi;
    for (int a = 0; a < 3; ++a) {
      const double c = u(rng), h = 0.02 + 0.3 * (u(rng) + 1);
      lo[a] = c - h, hi[a] = c + h;
    }
    const int sign = strict_sign_on_box(q, lo, hi);
    if (sign == 0) continue;
    ++strict;
    for (int s = 0; s < 200; ++s) {
      Vec3 p;
      for (int a = 0; a < 3; ++a) p[a] = lo[a] + (hi[a] - lo[a]) * 0.5 * (u(rng) + 1);
      ASSERT_EQ(q.eval(p) > 0 ? 1 : -1, sign) << "trial " << trial;
    }
  }
  EXPECT_GT(strict, 200);  // the bound decides often, not only never wrongly
}

TEST(BoxSign, SphereInsideOutsideAndAcross) {
  ClippedQuadric sphere;  // x^2 + y^2 + z^2 - 1 in the identity frame
  sphere.kind = CellKind::General;
  sphere.quadric.c = {1, 0, 0, 0, 1, 0, 0, 1, 0, -1};
  EXPECT_EQ(strict_sign_on_box(sphere, {-0.3, -0.3, -0.3}, {0.3, 0.3, 0.3}), -1);
  EXPECT_EQ(strict_sign_on_box(sphere, {1.5, 1.5, 1.5}, {1.8, 1.8, 1.8}), 1);
  EXPECT_EQ(strict_sign_on_box(sphere, {0.9, -0.1, -0.1}, {1.1, 0.1, 0.1}), 0);
}

TEST(BoxSign, BlendSignOfTheJitteredSphere) {
  const auto set = CellSet::cut(test::jittered_sphere_model(6, 0.01));
  ASSERT_NE(set->blend(), nullptr);
  // The cell holding p, and a box of half-size h around p inside it.
  auto sign_at = [&](const Vec3& p, double h) {
    for (std::uint32_t k = 0; k < set->size(); ++k)
      if ((*set)[k].surface.box.contains(p))
        return blend_sign_on_box(*set->blend(), set->cells(), k, p - Vec3::Constant(h),
                                 p + Vec3::Constant(h));
    ADD_FAILURE() << "no cell holds the point";
    return BlendSign::MayVanish;
  };
  // Radius 0.35 +- 0.01 around (0.5, 0.5, 0.5); cells of 1/4 per axis, boxes inside one.
  EXPECT_EQ(sign_at({0.4, 0.4, 0.4}, 0.05), BlendSign::Negative);
  EXPECT_EQ(sign_at({0.1, 0.1, 0.1}, 0.02), BlendSign::Positive);  // an empty leaf's filler
  EXPECT_EQ(sign_at({0.84, 0.55, 0.55}, 0.02), BlendSign::MayVanish);
}

}  // namespace
}  // namespace quadrics::core
