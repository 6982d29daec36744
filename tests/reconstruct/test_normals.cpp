// Normal estimation and orientation on analytic shapes and degenerate clouds.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <numbers>
#include <random>

#include "reconstruct/normals.hpp"
#include "reconstruct/reconstruct.hpp"

namespace quadrics {
namespace {

using Vec = Vec3;

void add(io::PointCloud& c, const Vec& p) {
  c.x.push_back(static_cast<float>(p[0]));
  c.y.push_back(static_cast<float>(p[1]));
  c.z.push_back(static_cast<float>(p[2]));
}

Vec unit_gaussian(std::mt19937& rng) {
  std::normal_distribution<double> g;
  Vec v{g(rng), g(rng), g(rng)};
  const double l = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  return {v[0] / l, v[1] / l, v[2] / l};
}

// Points on a sphere, with their outward normals.
void sample_sphere(io::PointCloud& c, std::vector<Vec>& truth, std::size_t n, const Vec& center,
                   double radius, unsigned seed) {
  std::mt19937 rng(seed);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec d = unit_gaussian(rng);
    add(c, {center[0] + radius * d[0], center[1] + radius * d[1], center[2] + radius * d[2]});
    truth.push_back(d);
  }
}

// Area-uniform points on a torus around z (rejection on the tube angle), outward normals.
void sample_torus(io::PointCloud& c, std::vector<Vec>& truth, std::size_t n, double major,
                  double minor, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> angle(0.0, 2.0 * std::numbers::pi), u(0.0, 1.0);
  while (c.size() < n) {
    const double phi = angle(rng), theta = angle(rng);
    if (u(rng) > (major + minor * std::cos(theta)) / (major + minor)) continue;
    const Vec normal{std::cos(theta) * std::cos(phi), std::cos(theta) * std::sin(phi),
                     std::sin(theta)};
    add(c, {(major + minor * std::cos(theta)) * std::cos(phi),
            (major + minor * std::cos(theta)) * std::sin(phi), minor * std::sin(theta)});
    truth.push_back(normal);
  }
}

double dot(const io::PointCloud& c, std::size_t i, const Vec& v) {
  return c.nx[i] * v[0] + c.ny[i] * v[1] + c.nz[i] * v[2];
}

struct Agreement {
  std::size_t flipped = 0;
  double mean_degrees = 0;  // unoriented angle to the truth
};

Agreement compare(const io::PointCloud& c, const std::vector<Vec>& truth) {
  Agreement a;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const double d = dot(c, i, truth[i]);
    a.flipped += d < 0.0;
    a.mean_degrees += std::acos(std::min(1.0, std::abs(d))) * 180.0 / std::numbers::pi;
  }
  a.mean_degrees /= static_cast<double>(c.size());
  return a;
}

void expect_unit_and_finite(const io::PointCloud& c) {
  ASSERT_TRUE(c.has_normals());
  ASSERT_EQ(c.nx.size(), c.size());
  for (std::size_t i = 0; i < c.size(); ++i) {
    const double l = std::sqrt(double(c.nx[i]) * c.nx[i] + double(c.ny[i]) * c.ny[i] +
                               double(c.nz[i]) * c.nz[i]);
    ASSERT_TRUE(std::isfinite(l)) << "point " << i;
    ASSERT_NEAR(l, 1.0, 1e-5) << "point " << i;
  }
}

// Normals estimated with the default options, each checked unit length and finite.
reconstruction::NormalReport estimate_and_check(io::PointCloud& cloud) {
  reconstruction::NormalReport report;
  reconstruction::estimate_normals(cloud, {}, &report);
  expect_unit_and_finite(cloud);
  return report;
}

TEST(Normals, SphereAllOutward) {
  io::PointCloud cloud;
  std::vector<Vec> truth;
  sample_sphere(cloud, truth, 20000, {0.3, -0.2, 0.1}, 2.0, 1);
  const reconstruction::NormalReport report = estimate_and_check(cloud);
  const Agreement a = compare(cloud, truth);
  EXPECT_EQ(a.flipped, 0u);
  EXPECT_LT(a.mean_degrees, 1.0);
  EXPECT_EQ(report.components, 1u);
  EXPECT_EQ(report.disagreeing, 0u);
  EXPECT_EQ(report.degenerate, 0u);
  EXPECT_EQ(report.points, cloud.size());
  EXPECT_EQ(report.k, 16u);
}

// Issue 15, item 2: the same sphere at 1e-30 gave 51 of 2000 normals radial, at 1e20 1544, and
// from 1e25 every neighbourhood was "coincident" (the index's float squared distances underflow
// and overflow). Estimated in a unit frame, every scale gives the unit sphere's normals.
TEST(Normals, SameNormalsAtAnyScale) {
  io::PointCloud unit;
  std::vector<Vec> truth;
  sample_sphere(unit, truth, 2000, {0.0, 0.0, 0.0}, 1.0, 3);
  io::PointCloud reference = unit;
  estimate_and_check(reference);
  const Agreement at_unit = compare(reference, truth);
  EXPECT_EQ(at_unit.flipped, 0u);
  EXPECT_LT(at_unit.mean_degrees, 2.0);  // 2000 points: PCA of 16 neighbours, ~1.2 degrees
  for (const double scale : {1e-30, 1e-10, 1e10, 1e20, 1e30}) {
    io::PointCloud scaled = unit;
    for (std::size_t i = 0; i < scaled.size(); ++i)
      scaled.x[i] = float(scaled.x[i] * scale), scaled.y[i] = float(scaled.y[i] * scale),
      scaled.z[i] = float(scaled.z[i] * scale);
    const reconstruction::NormalReport report = estimate_and_check(scaled);
    const Agreement a = compare(scaled, truth);
    EXPECT_EQ(a.flipped, 0u) << "scale " << scale;
    EXPECT_NEAR(a.mean_degrees, at_unit.mean_degrees, 0.01) << "scale " << scale;
    EXPECT_EQ(report.degenerate, 0u) << "scale " << scale;
  }
}

// ... and so does the reconstruction from those normals: 1, 226, 355 or 681 functions for the
// same shape before (issue 15, item 2).
TEST(Normals, ReconstructionFromEstimatedNormalsIsTheSameAtAnyScale) {
  std::vector<std::size_t> functions;
  for (const double scale : {1e-30, 1.0, 1e20, 1e30}) {
    io::PointCloud cloud;
    std::vector<Vec> truth;
    sample_sphere(cloud, truth, 2000, {0.0, 0.0, 0.0}, scale, 4);
    reconstruction::estimate_normals(cloud, {});
    core::ReconstructOptions options;
    options.error = 0.003;
    reconstruction::ReconstructStats stats;
    reconstruction::reconstruct(cloud, options, &stats);
    functions.push_back(stats.leaves);
  }
  for (const std::size_t n : functions) EXPECT_EQ(n, functions[1]);
}

TEST(Normals, TorusAllOutward) {
  io::PointCloud cloud;
  std::vector<Vec> truth;
  sample_torus(cloud, truth, 30000, 1.0, 0.3, 2);
  const reconstruction::NormalReport report = estimate_and_check(cloud);
  const Agreement a = compare(cloud, truth);
  EXPECT_EQ(a.flipped, 0u);
  EXPECT_LT(a.mean_degrees, 1.5);
  EXPECT_EQ(report.components, 1u);
  EXPECT_EQ(report.disagreeing, 0u);
}

TEST(Normals, SeparateSpheresAreSeededEach) {
  io::PointCloud cloud;
  std::vector<Vec> truth;
  sample_sphere(cloud, truth, 5000, {0, 0, 0}, 1.0, 3);
  sample_sphere(cloud, truth, 5000, {10, 0, -4}, 0.5, 4);
  reconstruction::NormalReport report;
  reconstruction::estimate_normals(cloud, {}, &report);
  EXPECT_EQ(report.components, 2u);
  EXPECT_EQ(compare(cloud, truth).flipped, 0u);
}

TEST(Normals, SameResultForAnyThreadCount) {
  io::PointCloud cloud;
  std::vector<Vec> truth;
  sample_torus(cloud, truth, 20000, 1.0, 0.4, 5);
  io::PointCloud one = cloud, two = cloud;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    reconstruction::estimate_normals(one, {});
  }
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
    reconstruction::estimate_normals(two, {});
  }
  reconstruction::estimate_normals(cloud, {});
  EXPECT_EQ(one.nx, two.nx);
  EXPECT_EQ(one.ny, two.ny);
  EXPECT_EQ(one.nz, two.nz);
  EXPECT_EQ(one.nz, cloud.nz);
}

// A wavy height field seen from above and from below.
io::PointCloud height_field(std::size_t side) {
  io::PointCloud c;
  for (std::size_t i = 0; i < side; ++i)
    for (std::size_t j = 0; j < side; ++j) {
      const double x = double(i) / double(side), y = double(j) / double(side);
      add(c, {x, y, 0.05 * std::sin(6.0 * x) * std::cos(4.0 * y)});
    }
  return c;
}

TEST(Normals, OrientTowardSensor) {
  for (double side : {1.0, -1.0}) {
    io::PointCloud cloud = height_field(100);
    reconstruction::NormalOptions options;
    options.orient_toward = Vec{0.5, 0.5, 3.0 * side};
    reconstruction::NormalReport report;
    reconstruction::estimate_normals(cloud, options, &report);
    for (std::size_t i = 0; i < cloud.size(); ++i) ASSERT_GT(cloud.nz[i] * side, 0.5f) << i;
    EXPECT_EQ(report.disagreeing, 0u);
    EXPECT_EQ(report.components, 0u);
  }
}

TEST(Normals, DisagreementCountsFlippedPoints) {
  io::PointCloud cloud;
  std::vector<Vec> truth;
  sample_sphere(cloud, truth, 20000, {0, 0, 0}, 1.0, 6);
  const reconstruction::PointIndex index(cloud);
  const reconstruction::NeighbourGraph graph = build_neighbour_graph(cloud, index, 16);
  reconstruction::estimate_unoriented_normals(cloud, index, graph);
  reconstruction::orient_by_propagation(cloud, graph);
  EXPECT_EQ(reconstruction::count_disagreeing(cloud, graph), 0u);
  std::size_t flipped = 0;
  for (std::size_t i = 0; i < cloud.size(); i += 20, ++flipped)  // 5%, isolated
    cloud.nx[i] = -cloud.nx[i], cloud.ny[i] = -cloud.ny[i], cloud.nz[i] = -cloud.nz[i];
  const std::size_t disagreeing = reconstruction::count_disagreeing(cloud, graph);
  EXPECT_GE(disagreeing, flipped * 9 / 10);
  EXPECT_LE(disagreeing, flipped * 11 / 10);
}

TEST(Normals, NeighbourGraphListsSelfFirstEvenAmongManyCopies) {
  io::PointCloud cloud;
  for (int i = 0; i < 40; ++i) add(cloud, {1, 1, 1});  // 40 copies, more than k
  for (int i = 0; i < 40; ++i) add(cloud, {double(i), 0, 0});
  const reconstruction::PointIndex index(cloud);
  const reconstruction::NeighbourGraph graph = build_neighbour_graph(cloud, index, 8);
  ASSERT_EQ(graph.size(), cloud.size());
  for (std::uint32_t i = 0; i < cloud.size(); ++i) EXPECT_EQ(graph.of(i)[0], i);
}

TEST(Normals, CollinearPointsGetAPerpendicularNormal) {
  io::PointCloud cloud;
  for (int i = 0; i < 200; ++i) add(cloud, {0.01 * i, 0.02 * i, -0.005 * i});
  const reconstruction::NormalReport report = estimate_and_check(cloud);
  EXPECT_EQ(report.degenerate, cloud.size());
  const double l = std::sqrt(1.0 + 4.0 + 0.25);
  for (std::size_t i = 0; i < cloud.size(); ++i)
    EXPECT_NEAR(dot(cloud, i, {1 / l, 2 / l, -0.5 / l}), 0.0, 1e-4);
}

TEST(Normals, CoincidentPointsGetADefinedNormal) {
  io::PointCloud cloud;
  for (int i = 0; i < 30; ++i) add(cloud, {2, 3, 4});
  const reconstruction::NormalReport report = estimate_and_check(cloud);
  EXPECT_EQ(report.degenerate, cloud.size());
}

TEST(Normals, TinyCloudsWork) {
  for (std::size_t n : {1, 2, 3, 5}) {
    io::PointCloud cloud;
    for (std::size_t i = 0; i < n; ++i) add(cloud, {double(i), double(i * i), 0.0});
    const reconstruction::NormalReport report = estimate_and_check(cloud);
    EXPECT_EQ(report.k, n);
  }
}

TEST(Normals, DuplicatedSurfacePointsWidenTheirNeighbourhood) {
  // Every point of a plane patch 20 times: its 16 nearest are all copies of itself.
  io::PointCloud cloud;
  for (int i = 0; i < 30; ++i)
    for (int j = 0; j < 30; ++j)
      for (int copy = 0; copy < 20; ++copy) add(cloud, {0.1 * i, 0.1 * j, 0.02 * i});
  const reconstruction::NormalReport report = estimate_and_check(cloud);
  EXPECT_EQ(report.degenerate, 0u);
  EXPECT_EQ(report.widened, cloud.size());
  const double l = std::sqrt(1.0 + 0.04);
  for (std::size_t i = 0; i < cloud.size(); ++i)
    ASSERT_NEAR(std::abs(dot(cloud, i, {-0.2 / l, 0.0, 1.0 / l})), 1.0, 1e-4) << i;
}

TEST(Normals, RejectsBadInput) {
  io::PointCloud empty;
  EXPECT_THROW(reconstruction::estimate_normals(empty, {}), std::runtime_error);
  io::PointCloud cloud = height_field(10);
  reconstruction::NormalOptions small;
  small.k = 2;
  EXPECT_THROW(reconstruction::estimate_normals(cloud, small), std::runtime_error);
  cloud.y[7] = std::nanf("");
  EXPECT_THROW(reconstruction::estimate_normals(cloud, {}), std::runtime_error);
}

}  // namespace
}  // namespace quadrics
