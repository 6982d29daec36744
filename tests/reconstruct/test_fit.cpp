#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <numbers>
#include <random>

#include "reconstruct/fit.hpp"
#include "reconstruct/reconstruct.hpp"
#include "reconstruct/weights.hpp"
#include "synthetic.hpp"

namespace quadrics {
namespace {

using test::distance_along;

// F of a fit as a polynomial in model coordinates, {x^2, xy, xz, x, y^2, yz, y, z^2, z, 1},
// recovered by least squares from evaluations (exact for a quadric).
Eigen::Matrix<double, 10, 1> model_polynomial(const reconstruction::QuadricFit& fit) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::Matrix<double, 40, 10> A;
  Eigen::Matrix<double, 40, 1> b;
  for (int r = 0; r < 40; ++r) {
    const double x = u(rng), y = u(rng), z = u(rng);
    A.row(r) << x * x, x * y, x * z, x, y * y, y * z, y, z * z, z, 1;
    b[r] = fit.eval(Vec3{x, y, z});
  }
  return A.colPivHouseholderQr().solve(b);
}

reconstruction::FitSample weighted_sample(const io::PointCloud& cloud, const Vec3& center,
                                          double R) {
  reconstruction::FitSample s;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Vec3 p = cloud.point(i);
    const double r = std::hypot(p[0] - center[0], p[1] - center[1], p[2] - center[2]);
    s.add(p, cloud.normal(i), reconstruction::bspline_weight(r, R));
  }
  return s;
}

void expect_recovers_height_field(const test::HeightPatch& patch) {
  const io::PointCloud cloud = test::sample_patch(patch, 0.3, 400, 3);
  const reconstruction::FitSample sample = weighted_sample(cloud, {0, 0, patch.z(0, 0)}, 1.0);
  // The height field's own frame (w = z): a patch tilted in the fit's frame is not a height
  // field of the same form there, except a plane.
  const reconstruction::WeightedMoments m = weighted_moments(sample);
  const reconstruction::QuadricFit fit = fit_bivariate(sample, m.center, {0, 0, 1});
  EXPECT_EQ(fit.kind, core::CellKind::Bivariate);
  EXPECT_TRUE(fit.box.is_empty()) << "a fit has no cell until it is placed in one";
  Eigen::Matrix<double, 10, 1> poly = model_polynomial(fit);
  // F = lambda (z - h(x, y)): normalize by the z coefficient, then compare with -h.
  ASSERT_GT(poly[8], 0) << "grad F must point along the normals (+z)";
  poly /= poly[8];
  const auto& k = patch.k;
  const double expected[10] = {-k[0], -k[1], 0, -k[3], -k[2], 0, -k[4], 0, 1, -k[5]};
  // Points are stored as floats: 1e-7 relative rounding.
  for (int i = 0; i < 10; ++i) EXPECT_NEAR(poly[i], expected[i], 1e-6) << "coefficient " << i;
}

// The RMS distance, over a grid of the patch, from the true surface to a bivariate fit of
// `cloud` (heights only, or heights and the normals' slopes).
double patch_misfit(const test::HeightPatch& patch, const io::PointCloud& cloud, bool slopes) {
  const reconstruction::FitSample sample = weighted_sample(cloud, {0, 0, patch.z(0, 0)}, 0.5);
  const reconstruction::WeightedMoments m = weighted_moments(sample);
  const reconstruction::QuadricFit fit = fit_bivariate(sample, m.center, {0, 0, 1}, slopes);
  double sum = 0;
  int count = 0;
  for (double x = -0.25; x <= 0.25; x += 0.025)
    for (double y = -0.25; y <= 0.25; y += 0.025, ++count) {
      const double d = fit.taubin_distance({x, y, patch.z(x, y)});
      sum += d * d;
    }
  return std::sqrt(sum / count);
}

// The patch sampled with Gaussian noise of `height_noise` on z and, on each normal, a random
// tangential tilt of up to `normal_tilt` (a slope error of that size).
io::PointCloud noisy_patch(const test::HeightPatch& patch, double height_noise,
                           double normal_tilt) {
  io::PointCloud cloud = test::sample_patch(patch, 0.3, 2000, 9);
  std::mt19937_64 rng(10);
  std::normal_distribution<double> noise(0.0, height_noise);
  std::uniform_real_distribution<double> tilt(-normal_tilt, normal_tilt);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    cloud.z[i] += float(noise(rng));
    cloud.nx[i] += float(tilt(rng)), cloud.ny[i] += float(tilt(rng));
  }
  return cloud;
}

TEST(BivariateFit, ExactNormalsFixTheShapeOfNoisyHeights) {
  const test::HeightPatch patch{{0.8, 0.3, -0.5, 0.2, -0.1, 0.05}};
  const io::PointCloud cloud = noisy_patch(patch, 0.01, 0.0);
  const double heights = patch_misfit(patch, cloud, false);
  const double with_slopes = patch_misfit(patch, cloud, true);
  // Only the offset is left to the heights' noise.
  EXPECT_LT(with_slopes, 0.5 * heights) << heights << " from the heights alone";
}

TEST(BivariateFit, NoisyNormalsWeighLittleBesideExactHeights) {
  const test::HeightPatch patch{{0.8, 0.3, -0.5, 0.2, -0.1, 0.05}};
  // Heights to 1e-4, slopes off by up to 0.3: the residuals' weighing trusts the heights.
  const io::PointCloud cloud = noisy_patch(patch, 1e-4, 0.3);
  const double heights = patch_misfit(patch, cloud, false);
  const double with_slopes = patch_misfit(patch, cloud, true);
  EXPECT_LT(with_slopes, 1.5 * heights) << heights << " from the heights alone";
  EXPECT_LT(with_slopes, 1e-4);
}

TEST(BivariateFit, RecoversATiltedPlaneInTheWeightedNormalFrame) {
  const test::HeightPatch plane{{0, 0, 0, 0.7, -0.4, 0.2}};
  const io::PointCloud cloud = test::sample_patch(plane, 0.3, 300, 8);
  const reconstruction::FitSample sample = weighted_sample(cloud, {0, 0, 0.2}, 1.0);
  const reconstruction::WeightedMoments m = weighted_moments(sample);
  const reconstruction::QuadricFit fit = fit_bivariate(sample, m.center, m.normal);
  Eigen::Matrix<double, 10, 1> poly = model_polynomial(fit);
  poly /= poly[8];
  const double expected[10] = {0, 0, 0, -0.7, 0, 0, 0.4, 0, 1, -0.2};
  for (int i = 0; i < 10; ++i) EXPECT_NEAR(poly[i], expected[i], 1e-6) << "coefficient " << i;
}

TEST(BivariateFit, RecoversAPlane) { expect_recovers_height_field({{0, 0, 0, 0.3, -0.2, 0.1}}); }

TEST(BivariateFit, RecoversAParaboloidPatch) {
  expect_recovers_height_field({{0.8, -0.3, 0.5, 0.2, 0.1, -0.05}});
}

TEST(BivariateFit, RecoversAHyperbolicParaboloidPatch) {
  expect_recovers_height_field({{0.6, 0.2, -0.7, 0.0, 0.0, 0.0}});
}

TEST(BivariateFit, DegenerateSamplesGiveFiniteCoefficients) {
  reconstruction::FitSample line, single, duplicates;
  for (int i = 0; i < 20; ++i) line.add({0.1 * i, 0.2, 0.3}, {0, 0, 1}, 1.0);
  single.add({0.5, 0.5, 0.5}, {0, 1, 0}, 1.0);
  for (int i = 0; i < 20; ++i) duplicates.add({0.2, 0.2, 0.2}, {1, 0, 0}, 0.5);
  for (const reconstruction::FitSample* s : {&line, &single, &duplicates}) {
    const reconstruction::WeightedMoments m = weighted_moments(*s);
    const reconstruction::QuadricFit fit = fit_bivariate(*s, m.center, m.normal);
    for (double c : fit.quadric.c) EXPECT_TRUE(std::isfinite(c));
    EXPECT_TRUE(std::isfinite(fit.frame.inv_scale));
    for (const Vec3& p : s->points) EXPECT_NEAR(fit.taubin_distance(p), 0, 1e-12);
  }
}

TEST(Moments, CancellingNormalsFallBackToThePointsPlaneAndReportAFold) {
  reconstruction::FitSample s;
  for (int i = 0; i < 10; ++i) {
    s.add({0.1 * i, 0.05 * (i % 3), 0.5}, {0, 0, 1}, 1.0);
    s.add({0.1 * i, 0.05 * (i % 3) + 0.01, 0.5}, {0, 0, -1}, 1.0);
  }
  const reconstruction::WeightedMoments m = weighted_moments(s);
  EXPECT_NEAR(std::abs(m.normal[2]), 1.0, 1e-12);
  EXPECT_EQ(m.min_normal_cos, -1);
}

TEST(AuxPoints, KeepOnlyConsistentSigns) {
  const std::vector<Vec3> points{{0, 0, 0}, {0.1, 0, 0}, {0, 0.1, 0}};
  const std::vector<Vec3> normals{{0, 0, 1}, {0, 0, 1}, {0, 0, 1}};
  const auto above = reconstruction::make_aux_point({0, 0, 0.5}, points, normals);
  ASSERT_TRUE(above);
  EXPECT_DOUBLE_EQ(above->distance, 0.5);
  const auto below = reconstruction::make_aux_point({0, 0, -0.25}, points, normals);
  ASSERT_TRUE(below);
  EXPECT_DOUBLE_EQ(below->distance, -0.25);
  const std::vector<Vec3> mixed{{0, 0, 1}, {0, 0, -1}, {0, 0, 1}};
  EXPECT_FALSE(reconstruction::make_aux_point({0, 0, 0.5}, points, mixed));
}

TEST(GeneralFit, NeedsAuxiliaryPoints) {
  reconstruction::FitSample s;
  s.add({0, 0, 0}, {0, 0, 1}, 1);
  EXPECT_FALSE(reconstruction::fit_general(s, {0, 0, 0}, {}));
}

// Points of the plane z = 0.2 moved along their normals: auxiliary points at exactly their
// signed distances, half above and half below.
TEST(OffsetAuxPoints, LieAtTheirSignedDistancesFromAPlane) {
  reconstruction::FitSample s;
  for (int i = 0; i < 40; ++i) s.add({0.01 * i, 0.02 * (i % 7), 0.2}, {0, 0, 1}, 1);
  const std::vector<reconstruction::AuxPoint> aux = reconstruction::offset_aux_points(s, 0.05);
  ASSERT_EQ(aux.size(), 16u);
  int above = 0;
  for (const reconstruction::AuxPoint& a : aux) {
    EXPECT_NEAR(a.q[2] - 0.2, a.distance, 1e-12);
    EXPECT_DOUBLE_EQ(std::abs(a.distance), 0.05);
    above += a.distance > 0;
  }
  EXPECT_EQ(above, 8);
  EXPECT_TRUE(reconstruction::offset_aux_points({}, 0.05).empty());
}

// A patch of the cylinder x^2 + y^2 = r^2 whose points lie on it exactly but whose normals are
// those of 256 facets (up to 0.7 degrees off, as a mesh's face normals). Weighed one to one,
// the normals pull the quadric off the points; balanced, the fit follows the points.
TEST(GeneralFit, BalancedNormalsFollowThePointsOverFacetNormals) {
  const double r = 0.5, facet = 2 * std::numbers::pi / 256;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> angle(-0.5, 0.5), height(-0.3, 0.3);
  reconstruction::FitSample s;
  for (int i = 0; i < 2000; ++i) {
    const double a = angle(rng), flat = (std::floor(a / facet) + 0.5) * facet;
    s.add({r * std::cos(a), r * std::sin(a), height(rng)}, {std::cos(flat), std::sin(flat), 0}, 1);
  }
  const std::vector<reconstruction::AuxPoint> aux = reconstruction::offset_aux_points(s, 0.1);
  const auto fixed = reconstruction::fit_general(s, {r, 0, 0}, aux);
  const auto balanced = reconstruction::fit_general(s, {r, 0, 0}, aux, true);
  ASSERT_TRUE(fixed && balanced);
  auto worst = [&](const reconstruction::QuadricFit& fit) {
    double d = 0;
    for (const Vec3& p : s.points) d = std::max(d, fit.taubin_distance(p));
    return d;
  };
  EXPECT_LT(worst(*balanced), 2e-5 * r);
  EXPECT_GT(worst(*fixed), 10 * worst(*balanced)) << worst(*fixed) << " vs " << worst(*balanced);
  for (std::size_t i = 0; i < s.size(); i += 50)  // still oriented along the normals
    EXPECT_GT(balanced->gradient(s.points[i]).dot(s.normals[i]), 0);
}

// One reconstruction with a huge error threshold: the root's single general quadric.
reconstruction::QuadricFit root_fit(const io::PointCloud& cloud, core::Model* out = nullptr) {
  core::ReconstructOptions options;
  options.error = 10;
  core::Model model = reconstruction::reconstruct(cloud, options);
  EXPECT_EQ(model.nodes.size(), 1u);
  EXPECT_EQ(model.cells().size(), 1u);
  reconstruction::QuadricFit fit = model.nodes[0].surface;
  if (out) *out = std::move(model);
  return fit;
}

// Max distance of fresh surface samples (input coordinates) to the fit's zero set, measured
// along the exact normal, as a fraction of `radius` (input units).
template <class Surface>
double max_fresh_distance(const core::Model& model, const reconstruction::QuadricFit& fit,
                          Surface&& surface, double radius) {
  std::mt19937_64 rng(99);
  double worst = 0;
  for (int i = 0; i < 2000; ++i) {
    const auto [p, n] = surface(rng);
    const Vec3 q = test::to_normalized(model, p);
    const double len = std::hypot(n[0], n[1], n[2]);
    const double d = distance_along(fit, q, {n[0] / len, n[1] / len, n[2] / len});
    worst = std::max(worst, d * model.transform.scale() / radius);
  }
  return worst;
}

void expect_outward(const core::Model& model, const reconstruction::QuadricFit& fit,
                    const io::PointCloud& cloud) {
  for (std::size_t i = 0; i < cloud.size(); i += 97) {
    const Vec3 g = fit.gradient(test::to_normalized(model, cloud.point(i)));
    const Vec3 n = cloud.normal(i);
    EXPECT_GT(g[0] * n[0] + g[1] * n[1] + g[2] * n[2], 0) << "grad F must point outward";
  }
}

TEST(GeneralFit, OneQuadricRecoversASphere) {
  const test::Ellipsoid sphere{{0.2, -0.1, 0.3}, {0.7, 0.7, 0.7}};
  const io::PointCloud cloud = test::sample_ellipsoid(sphere, 5000, 1);
  core::Model model;
  const reconstruction::QuadricFit fit = root_fit(cloud, &model);
  EXPECT_EQ(fit.kind, core::CellKind::General);
  auto surface = [&](std::mt19937_64& rng) {
    const Vec3 d = test::random_direction(rng);
    return std::pair{sphere.point(d), sphere.normal(d)};
  };
  EXPECT_LT(max_fresh_distance(model, fit, surface, 0.7), 1e-4);
  expect_outward(model, fit, cloud);
}

TEST(GeneralFit, OneQuadricRecoversAnEllipsoid) {
  const test::Ellipsoid ellipsoid{{1, 2, 3}, {0.5, 0.3, 0.2}};
  const io::PointCloud cloud = test::sample_ellipsoid(ellipsoid, 5000, 2);
  core::Model model;
  const reconstruction::QuadricFit fit = root_fit(cloud, &model);
  EXPECT_EQ(fit.kind, core::CellKind::General);
  auto surface = [&](std::mt19937_64& rng) {
    const Vec3 d = test::random_direction(rng);
    return std::pair{ellipsoid.point(d), ellipsoid.normal(d)};
  };
  EXPECT_LT(max_fresh_distance(model, fit, surface, 0.2), 1e-4);
  expect_outward(model, fit, cloud);
}

TEST(GeneralFit, OneQuadricRecoversACylinder) {
  const double r = 0.3, half = 1.0;
  const io::PointCloud cloud = test::sample_cylinder(r, half, 5000, 3);
  core::Model model;
  const reconstruction::QuadricFit fit = root_fit(cloud, &model);
  EXPECT_EQ(fit.kind, core::CellKind::General);
  auto surface = [&](std::mt19937_64& rng) {
    std::uniform_real_distribution<double> a(0, 6.283185307179586), z(-half, half);
    const double t = a(rng);
    return std::pair{Vec3{r * std::cos(t), r * std::sin(t), z(rng)},
                     Vec3{std::cos(t), std::sin(t), 0}};
  };
  EXPECT_LT(max_fresh_distance(model, fit, surface, r), 1e-4);
  expect_outward(model, fit, cloud);
}

TEST(GeneralFit, NoiseOfOneThousandthKeepsTheErrorOnCleanSamplesBelowHalfAPercent) {
  const test::Ellipsoid ellipsoid{{0, 0, 0}, {0.5, 0.4, 0.3}};
  io::PointCloud cloud = test::sample_ellipsoid(ellipsoid, 20000, 4);
  const double diagonal = 2 * std::sqrt(0.25 + 0.16 + 0.09);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 0.001 * diagonal);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    cloud.x[i] += float(noise(rng)), cloud.y[i] += float(noise(rng)),
        cloud.z[i] += float(noise(rng));
  }
  core::Model model;
  const reconstruction::QuadricFit fit = root_fit(cloud, &model);
  auto surface = [&](std::mt19937_64& g) {
    const Vec3 d = test::random_direction(g);
    return std::pair{ellipsoid.point(d), ellipsoid.normal(d)};
  };
  EXPECT_LT(max_fresh_distance(model, fit, surface, diagonal), 0.005);
}

}  // namespace
}  // namespace quadrics
