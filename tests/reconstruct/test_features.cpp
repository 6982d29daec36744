// Sharp features (reconstruct/features.hpp): normal clustering, re-framing a quadric, the edge
// and corner functions of exact creases, and reconstructions of the synthetic solids
// (test_support/solids.hpp) against the solids themselves, with features on and off; smooth
// surfaces get no feature cells.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "mesh/mesh_distance.hpp"
#include "mesh/sampler.hpp"
#include "quadric_core/cell_set.hpp"
#include "reconstruct/features.hpp"
#include "reconstruct/reconstruct.hpp"
#include "synthetic.hpp"
#include "test_support/solids.hpp"

namespace quadrics {
namespace {

using reconstruction::FitSample;

constexpr double kSharp = 30 * std::numbers::pi / 180;

// Points on the planes through `p` with normals `n`, each over a square of side 2 * `extent`
// around p, with their exact normals and unit weights, `per_plane` each.
FitSample planes_sample(const std::vector<Vec3>& normals, const Vec3& p, double extent,
                        int per_plane, std::uint64_t seed, bool keep_inside = true) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-extent, extent);
  FitSample s;
  for (const Vec3& n0 : normals) {
    const Vec3 n = n0.normalized();
    Vec3 a = n.unitOrthogonal(), b = n.cross(a);
    for (int i = 0; i < per_plane;) {
      const Vec3 q = p + u(rng) * a + u(rng) * b;
      // Only the part of each plane inside every other plane's half-space (the solid's face).
      bool inside = true;
      for (const Vec3& m : normals)
        if (keep_inside && m.normalized().dot(q - p) > 1e-12) inside = false;
      if (!inside) continue;
      s.add(q, n, 1.0);
      ++i;
    }
  }
  return s;
}

TEST(ClusterNormals, FindsTwoTightGroupsAtAnEdge) {
  const FitSample s = planes_sample({{1, 0, 0}, {0, 1, 0}}, {0, 0, 0}, 0.1, 200, 1);
  const auto c = reconstruction::cluster_normals(s, kSharp);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->count, 2);
  // Each group is one face's normal exactly.
  for (int k = 0; k < c->count; ++k)
    EXPECT_TRUE((c->mean[k] - Vec3(1, 0, 0)).norm() < 1e-12 ||
                (c->mean[k] - Vec3(0, 1, 0)).norm() < 1e-12);
}

TEST(ClusterNormals, FindsThreeAtACornerAndRefusesFive) {
  const auto three = reconstruction::cluster_normals(
      planes_sample({{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, {0, 0, 0}, 0.1, 200, 2), kSharp);
  ASSERT_TRUE(three);
  EXPECT_EQ(three->count, 3);
  // Five faces around an apex: more directions than a corner function holds.
  std::vector<Vec3> five;
  for (int k = 0; k < 5; ++k) {
    const double a = 2 * std::numbers::pi * k / 5;
    five.push_back({std::cos(a), std::sin(a), 0.8});
  }
  EXPECT_FALSE(
      reconstruction::cluster_normals(planes_sample(five, {0, 0, 0}, 0.1, 100, 3, false), kSharp));
}

TEST(ClusterNormals, AGradualTurnIsNotAFeature) {
  // A quarter of a cylinder: normals sweep 90 degrees continuously.
  FitSample s;
  for (int i = 0; i < 400; ++i) {
    const double a = 0.5 * std::numbers::pi * i / 399, z = 0.001 * (i % 17);
    s.add({std::cos(a), std::sin(a), z}, {std::cos(a), std::sin(a), 0}, 1.0);
  }
  EXPECT_FALSE(reconstruction::cluster_normals(s, kSharp));
  // Within the angle: nothing to cluster.
  EXPECT_FALSE(reconstruction::cluster_normals(
      planes_sample({{1, 0, 0}, {1, 0.2, 0}}, {0, 0, 0}, 0.1, 100, 4, false), kSharp));
}

TEST(Reframe, IsTheSameFunctionInAnotherFrame) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  core::Quadric q;
  for (double& c : q.c) c = u(rng);
  const core::LocalFrame from{{0.3, -0.2, 0.5}, 7.0}, to{{0.25, -0.1, 0.45}, 3.0};
  const core::Quadric r = reconstruction::reframe(q, from, to);
  for (int i = 0; i < 20; ++i) {
    const Vec3 p{0.3 + 0.1 * u(rng), -0.2 + 0.1 * u(rng), 0.5 + 0.1 * u(rng)};
    // Divided by to's scale over from's: a local distance of `from` in `to`'s units.
    EXPECT_NEAR(r.eval(to.to_local(p)), q.eval(from.to_local(p)) * 3.0 / 7.0, 1e-12);
  }
}

TEST(FitFeature, ConvexEdgeIsMaxAndConcaveEdgeIsMin) {
  const Vec3 edge{0.5, 0.5, 0.5};
  // Convex: the solid is x < 0.5 and y < 0.5 (outward normals +x, +y).
  FitSample convex = planes_sample({{1, 0, 0}, {0, 1, 0}}, edge, 0.05, 200, 6);
  auto c = reconstruction::cluster_normals(convex, kSharp);
  ASSERT_TRUE(c);
  auto fit = reconstruction::fit_feature(convex, *c, edge);
  ASSERT_TRUE(fit);
  EXPECT_EQ(fit->kind, core::CellKind::Edge);
  EXPECT_EQ(fit->outer, core::SheetOp::Max);
  EXPECT_LT(fit->eval({0.45, 0.45, 0.5}), 0);  // inside the solid
  EXPECT_GT(fit->eval({0.55, 0.45, 0.5}), 0);  // beyond one face
  EXPECT_GT(fit->eval({0.52, 0.52, 0.5}), 0);  // beyond the edge
  for (std::size_t i = 0; i < convex.size(); ++i)
    EXPECT_LT(fit->taubin_distance(convex.points[i]), 1e-9);
  // Concave: the solid is x < 0.5 or y < 0.5 (an L's inner corner): outward normals -x on the
  // face y > 0.5... built as the complement's convex edge with flipped normals.
  FitSample concave = planes_sample({{1, 0, 0}, {0, 1, 0}}, edge, 0.05, 200, 7);
  for (Vec3& n : concave.normals) n = -n;
  c = reconstruction::cluster_normals(concave, kSharp);
  ASSERT_TRUE(c);
  fit = reconstruction::fit_feature(concave, *c, edge);
  ASSERT_TRUE(fit);
  EXPECT_EQ(fit->outer, core::SheetOp::Min);
  EXPECT_GT(fit->eval({0.45, 0.45, 0.5}), 0);  // outside: the notch
  EXPECT_LT(fit->eval({0.55, 0.45, 0.5}), 0);
}

TEST(FitFeature, MixedCornerNestsTheOddSheetOutside) {
  // An L-shaped union's top corner at its inner edge: the top face (+z) meets both walls
  // convexly, the walls meet each other concavely: max(F_top, min(F_a, F_b)).
  const Vec3 corner{0.5, 0.5, 0.5};
  FitSample s;
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> u(0, 0.05);
  for (int i = 0; i < 300; ++i) {
    // Walls: x = 0.5 for y > 0.5 (normal -x... outward of the union {x < .5} or {y < .5}),
    const double a = u(rng), b = u(rng);
    s.add({0.5, 0.5 + a, 0.5 - b}, {1, 0, 0}, 1.0);
    s.add({0.5 + a, 0.5, 0.5 - b}, {0, 1, 0}, 1.0);
    // Top: z = 0.5 over the union near the corner (x < .5 or y < .5).
    const double x = 0.45 + 2 * u(rng), y = 0.45 + 2 * u(rng);
    if (x < 0.5 || y < 0.5) s.add({x, y, 0.5}, {0, 0, 1}, 1.0);
  }
  const auto c = reconstruction::cluster_normals(s, kSharp);
  ASSERT_TRUE(c);
  ASSERT_EQ(c->count, 3);
  const auto fit = reconstruction::fit_feature(s, *c, corner);
  ASSERT_TRUE(fit);
  EXPECT_EQ(fit->kind, core::CellKind::Corner);
  EXPECT_EQ(fit->outer, core::SheetOp::Max);
  EXPECT_EQ(fit->inner, core::SheetOp::Min);
  EXPECT_LT(fit->eval({0.45, 0.55, 0.45}), 0);  // in the union, under the top
  EXPECT_GT(fit->eval({0.55, 0.55, 0.45}), 0);  // in the notch
  EXPECT_GT(fit->eval({0.45, 0.45, 0.55}), 0);  // above the top
}

// The solids, sampled with exact normals, reconstructed at the defaults.
struct SolidRun {
  core::Model model;
  reconstruction::ReconstructStats stats;
};

SolidRun reconstruct_solid(const io::TriangleMesh& mesh, bool features, std::size_t points) {
  mesh::SampleOptions so;
  so.count = points;
  so.seed = 1;
  core::ReconstructOptions ro;
  if (!features) ro.sharp_angle = 0;
  SolidRun run;
  run.model = reconstruction::reconstruct(mesh::sample_mesh(mesh, so), ro, &run.stats);
  return run;
}

// The nearest t at which the ray hits the mesh (Moller-Trumbore over every triangle), or inf.
double first_hit(const io::TriangleMesh& mesh, const Vec3& o, const Vec3& d) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& t : mesh.triangles) {
    auto v = [&](int i) {
      const auto& p = mesh.vertices[t[std::size_t(i)]];
      return Vec3(p[0], p[1], p[2]);
    };
    const Vec3 e1 = v(1) - v(0), e2 = v(2) - v(0), pv = d.cross(e2);
    const double det = e1.dot(pv);
    if (std::abs(det) < 1e-300) continue;
    const Vec3 tv = o - v(0);
    const double u = tv.dot(pv) / det;
    const Vec3 qv = tv.cross(e1);
    const double w = d.dot(qv) / det, s = e2.dot(qv) / det;
    if (u >= 0 && w >= 0 && u + w <= 1 && s > 0) best = std::min(best, s);
  }
  return best;
}

// Rays at the solid from outside, aimed within 0.8 of its box: the blended surface's hits
// against the solid's own.
struct RayCheck {
  int hits = 0, wrong_first_hit = 0;
  double worst = 0, mean = 0;  // hits' distances to the solid, of its diagonal
};

RayCheck shoot_rays(const core::Model& model, const io::TriangleMesh& solid) {
  const auto set = core::CellSet::cut(model);
  const mesh::MeshDistance truth(solid);
  const double diagonal = mesh::vertex_box_diagonal(solid);
  std::mt19937_64 rng(9);
  std::normal_distribution<double> g(0, 1);
  RayCheck check;
  for (int i = 0; i < 1000; ++i) {
    const Vec3 dir = Vec3(g(rng), g(rng), g(rng)).normalized();
    const Vec3 target = 0.8 * Vec3(g(rng), g(rng), g(rng)).cwiseMin(1).cwiseMax(-1);
    const Ray ray{set->transform().to_normalized(Vec3(target - 4 * dir)),
                  set->transform().to_normalized(Vec3(target)) -
                      set->transform().to_normalized(Vec3(target - 4 * dir))};
    double best = std::numeric_limits<double>::infinity();
    for (std::uint32_t k = 0; k < set->size(); ++k)
      if (auto h = set->intersect(k, ray, 0, best)) best = h->t;
    // The first hit is the solid's first hit (a surface missed, as a face lying on the root
    // box was, shows as a later hit on the far side, still on the solid).
    const double truth_t = first_hit(solid, target - 4 * dir, 4 * dir);
    if (std::isfinite(best) != std::isfinite(truth_t) ||
        (std::isfinite(best) && std::abs(best - truth_t) > 1e-3))
      ++check.wrong_first_hit;
    if (!std::isfinite(best)) continue;
    ++check.hits;
    const Vec3 p = set->transform().to_input(Vec3(ray.origin + best * ray.direction));
    const double d = truth.distance({p[0], p[1], p[2]}) / diagonal;
    check.worst = std::max(check.worst, d);
    check.mean += d;
  }
  if (check.hits) check.mean /= check.hits;
  return check;
}

TEST(SharpSolids, FeatureCellsFitWithFewerFunctionsAndStayOnTheSolid) {
  for (const test::NamedSolid& solid : test::sharp_solids()) {
    SCOPED_TRACE(solid.name);
    const SolidRun on = reconstruct_solid(solid.mesh, true, 40000);
    const SolidRun off = reconstruct_solid(solid.mesh, false, 40000);
    EXPECT_GT(on.stats.edge + on.stats.corner, 0u);
    EXPECT_EQ(off.stats.edge + off.stats.corner, 0u);
    EXPECT_LT(on.stats.leaves, off.stats.leaves);
    EXPECT_LT(on.stats.max_leaf_error, off.stats.max_leaf_error);
    const RayCheck check = shoot_rays(on.model, solid.mesh);
    EXPECT_GT(check.hits, 300);
    EXPECT_LT(check.worst, 5e-4);
    // Rays grazing a crease within the reconstruction's error may disagree.
    EXPECT_LE(check.wrong_first_hit, 3);
  }
}

// The capped cylinder's side is a quadric: general quadrics fit it exactly where height fields
// stop at the error, and the edges' feature cells then leave the model several times closer to
// the solid than without them (issue 14's 2x; height fields on the side gave 1.15x).
TEST(SharpSolids, CappedCylinderIsCloserWithFeaturesOnQuadricSides) {
  const io::TriangleMesh solid = test::capped_cylinder();
  const SolidRun on = reconstruct_solid(solid, true, 40000);
  const SolidRun off = reconstruct_solid(solid, false, 40000);
  EXPECT_GT(on.stats.general, 0u);
  const RayCheck with = shoot_rays(on.model, solid), without = shoot_rays(off.model, solid);
  EXPECT_LT(2 * with.mean, without.mean) << with.mean << " vs " << without.mean;
}

TEST(SharpSolids, SmoothSurfacesGetNoFeatureCells) {
  core::ReconstructOptions ro;
  reconstruction::ReconstructStats stats;
  reconstruction::reconstruct(test::sample_torus(1.0, 0.35, 40000, 3), ro, &stats);
  EXPECT_EQ(stats.edge + stats.corner, 0u);
  reconstruction::reconstruct(test::sample_ellipsoid({{0, 0, 0}, {1, 0.6, 0.4}}, 40000, 4), ro,
                              &stats);
  EXPECT_EQ(stats.edge + stats.corner, 0u);
}

}  // namespace
}  // namespace quadrics
