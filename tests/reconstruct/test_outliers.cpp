// remove_outliers: uniform outliers around a sphere are removed, the sphere's points stay.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "reconstruct/outliers.hpp"
#include "synthetic.hpp"

namespace quadrics {
namespace {

constexpr double kRadius = 0.3;
const Vec3 kCenter{0.5, 0.5, 0.5};

// n points on the sphere, then `outliers` uniform in its bounding cube with random normals.
io::PointCloud sphere_with_outliers(std::size_t n, std::size_t outliers, std::uint64_t seed) {
  io::PointCloud cloud = test::sample_ellipsoid({kCenter, {kRadius, kRadius, kRadius}}, n, seed);
  std::mt19937_64 rng(seed + 1);
  std::uniform_real_distribution<double> u(kCenter[0] - kRadius, kCenter[0] + kRadius);
  for (std::size_t i = 0; i < outliers; ++i)
    test::add_point(cloud, {u(rng), u(rng), u(rng)}, test::random_direction(rng));
  return cloud;
}

double distance_to_sphere(const io::PointCloud& cloud, std::size_t i) {
  return std::abs((cloud.point(i) - kCenter).norm() - kRadius);
}

TEST(Outliers, UniformOutliersGoAndTheSurfaceStays) {
  // Half of the cloud is outliers: a mean-plus-deviation test would keep them all.
  io::PointCloud cloud = sphere_with_outliers(100000, 100000, 5);
  const std::size_t removed = reconstruction::remove_outliers(cloud);
  std::size_t far = 0, on_surface = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const double d = distance_to_sphere(cloud, i);
    if (d > 0.01) ++far;  // ~3 spacings off the surface
    if (d < 1e-6) ++on_surface;
  }
  // At this density a uniform outlier is only ~2.5x farther from its neighbours than a surface
  // point (5x in a 1M-point bunny, where 99.8% go): clusters of outliers stay.
  EXPECT_GT(removed, 90000u);
  EXPECT_LT(far, 4000u);          // of ~90000 outliers that far from the sphere
  EXPECT_GT(on_surface, 99000u);  // of the 100000 sphere points
  EXPECT_EQ(cloud.size(), cloud.nx.size());
}

TEST(Outliers, CleanSurfaceLosesAlmostNothing) {
  io::PointCloud cloud = sphere_with_outliers(40000, 0, 6);
  EXPECT_LT(reconstruction::remove_outliers(cloud), 40u);
}

TEST(Outliers, KeepsTheOrderOfThePointsThatStay) {
  io::PointCloud cloud = sphere_with_outliers(2000, 0, 7);
  const io::PointCloud before = cloud;
  // A far point in the middle of the list.
  cloud.x.insert(cloud.x.begin() + 1000, 5.0f), cloud.y.insert(cloud.y.begin() + 1000, 5.0f);
  cloud.z.insert(cloud.z.begin() + 1000, 5.0f), cloud.nx.insert(cloud.nx.begin() + 1000, 1.0f);
  cloud.ny.insert(cloud.ny.begin() + 1000, 0.0f), cloud.nz.insert(cloud.nz.begin() + 1000, 0.0f);
  ASSERT_EQ(reconstruction::remove_outliers(cloud), 1u);
  EXPECT_EQ(cloud.x, before.x);
  EXPECT_EQ(cloud.nz, before.nz);
}

TEST(Outliers, BadOptionsFailNamingTheOption) {
  io::PointCloud cloud = sphere_with_outliers(200, 0, 8);
  EXPECT_THROW(reconstruction::remove_outliers(cloud, {2, 3.0}), std::runtime_error);
  EXPECT_THROW(reconstruction::remove_outliers(cloud, {16, 0.5}), std::runtime_error);
}

}  // namespace
}  // namespace quadrics
