// Blended shading normals: exact where neighbouring cells agree, the cell's own normal deep
// inside it, and continuous across a face where the pieces meet at a kink.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "quadric_core/blended_normal.hpp"
#include "test_support/analytic_models.hpp"

namespace quadrics {
namespace {

// Accurate for tiny angles too (acos is not).
double angle_deg(const Vec3& a, const Vec3& b) {
  const double cx = a[1] * b[2] - a[2] * b[1], cy = a[2] * b[0] - a[0] * b[2],
               cz = a[0] * b[1] - a[1] * b[0];
  const double d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  return std::atan2(std::sqrt(cx * cx + cy * cy + cz * cz), d) * 180 / M_PI;
}

core::LeafCell cell(Vec3 lo, Vec3 hi) {
  core::LeafCell c;
  core::ClippedQuadric& s = c.surface;
  s.box.lo = lo, s.box.hi = hi;
  for (int a = 0; a < 3; ++a) s.frame.center[a] = s.box.center(a);
  s.frame.inv_scale = 1 / s.box.diagonal();
  s.kind = core::CellKind::General;
  return c;
}

// The blender shares its cells through a CellSet (identity transform: the normalized frame).
std::shared_ptr<const core::CellSet> cell_set(std::vector<core::LeafCell> cells) {
  return std::make_shared<const core::CellSet>(std::move(cells), core::ModelTransform());
}

// The plane z = k x (F = z - k x), in the cell's local frame.
core::Quadric plane_in(const core::LocalFrame& f, double k) {
  const double s = f.inv_scale;
  // F = (x_l / s + cx) * -k + (z_l / s + cz)
  return core::Quadric{
      {0, 0, 0, -k / (2 * s), 0, 0, 0, 0, 1 / (2 * s), f.center[2] - k * f.center[0]}};
}

TEST(NormalBlender, AgreeingCellsGiveTheExactNormal) {
  std::vector<core::LeafCell> cells;
  const Vec3 c{0.5, 0.5, 0.5};
  for (int i = 0; i < 8; ++i) {
    const Vec3 lo{0.5 * (i & 1), 0.5 * ((i >> 1) & 1), 0.5 * ((i >> 2) & 1)};
    core::LeafCell l = cell(lo, {lo[0] + 0.5, lo[1] + 0.5, lo[2] + 0.5});
    l.surface.quadric = test::in_frame(test::ellipsoid(c, {0.3, 0.3, 0.3}), l.surface.frame);
    cells.push_back(l);
  }
  const core::NormalBlender blender(cell_set(cells));
  EXPECT_EQ(blender.neighbors(0).size(), 7u);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g;
  for (int k = 0; k < 2000; ++k) {
    Vec3 d{g(rng), g(rng), g(rng)};
    const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    for (double& x : d) x /= len;
    const Vec3 p{c[0] + 0.3 * d[0], c[1] + 0.3 * d[1], c[2] + 0.3 * d[2]};
    const std::uint32_t in =
        std::uint32_t((p[0] >= 0.5) | ((p[1] >= 0.5) << 1) | ((p[2] >= 0.5) << 2));
    EXPECT_LT(angle_deg(blender.normal(in, p), d), 1e-6);
  }
}

TEST(NormalBlender, KinkIsSmoothedAcrossTheFaceAndUntouchedInside) {
  // Two cells meeting at x = 0: z = 0 on the left, z = 0.2 x on the right (11.3 degrees apart).
  std::vector<core::LeafCell> cells{cell({-1, -1, -1}, {0, 1, 1}), cell({0, -1, -1}, {1, 1, 1}),
                                    cell({5, 5, 5}, {6, 6, 6})};
  cells[0].surface.quadric = plane_in(cells[0].surface.frame, 0.0);
  cells[1].surface.quadric = plane_in(cells[1].surface.frame, 0.2);
  cells[2].surface.quadric = plane_in(cells[2].surface.frame, 0.0);
  const core::NormalBlender blender(cell_set(cells));
  ASSERT_EQ(blender.neighbors(0).size(), 1u);
  EXPECT_EQ(blender.neighbors(0)[0], 1u);
  EXPECT_TRUE(blender.neighbors(2).empty());

  auto on_surface = [](double x) { return Vec3{x, 0.1, x > 0 ? 0.2 * x : 0.0}; };
  auto normal_at = [&](double x) { return blender.normal(x < 0 ? 0u : 1u, on_surface(x)); };
  const Vec3 up{0, 0, 1};
  const double tilt = std::sqrt(1 + 0.04);
  const Vec3 right_up{-0.2 / tilt, 0, 1 / tilt};
  // Deeper than the margin (0.25 of the smallest extent, 1): exactly the cell's own normal.
  EXPECT_LT(angle_deg(normal_at(-0.5), up), 1e-12);
  EXPECT_LT(angle_deg(normal_at(0.5), right_up), 1e-12);
  // Across the face: the raw normals jump by 11.3 degrees, the blended one is continuous.
  EXPECT_NEAR(angle_deg(up, right_up), 11.31, 0.01);
  EXPECT_LT(angle_deg(normal_at(-1e-9), normal_at(1e-9)), 1e-5);
  double worst_step = 0;
  for (double x = -0.3; x < 0.3; x += 1e-3)
    worst_step = std::max(worst_step, angle_deg(normal_at(x), normal_at(x + 1e-3)));
  EXPECT_LT(worst_step, 0.2);  // degrees per 1e-3 of travel; the whole turn spans the margins
}

}  // namespace
}  // namespace quadrics
