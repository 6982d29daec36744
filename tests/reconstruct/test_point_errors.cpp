// A node's point errors and the noise floor, on a noisy plane whose fit is known exactly.
#include <gtest/gtest.h>

#include <numeric>
#include <random>

#include "reconstruct/fit.hpp"
#include "reconstruct/point_errors.hpp"
#include "synthetic.hpp"

namespace quadrics {
namespace {

constexpr double kSigma = 0.002;

// The plane z = height as a fit: F = z - height, grad F = +z.
reconstruction::QuadricFit plane_fit(double height) {
  reconstruction::HeightField field;
  field.origin = {0.5, 0.5, height};
  return reconstruction::bivariate_quadric(field);
}

// n points on z = 0.5 over the unit square, Gaussian noise kSigma along z.
io::PointCloud noisy_plane(std::size_t n) {
  io::PointCloud cloud;
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> noise(0.0, kSigma);
  for (std::size_t i = 0; i < n; ++i)
    test::add_point(cloud, {u(rng), u(rng), 0.5 + noise(rng)}, {0, 0, 1});
  return cloud;
}

std::vector<std::uint32_t> all_points(const io::PointCloud& cloud) {
  std::vector<std::uint32_t> ids(cloud.size());
  std::iota(ids.begin(), ids.end(), 0u);
  return ids;
}

const Box3 kUnitCube{{0, 0, 0}, {1, 1, 1}};

TEST(PointErrors, MaxRmsAndCountsOfANoisyPlane) {
  const io::PointCloud cloud = noisy_plane(40000);
  const reconstruction::PointErrors e =
      reconstruction::point_errors(plane_fit(0.5), kUnitCube, cloud, all_points(cloud));
  EXPECT_EQ(e.count(), cloud.size());
  EXPECT_NEAR(e.rms(), kSigma, 0.03 * kSigma);
  EXPECT_GT(e.max, 3.5 * kSigma);
  EXPECT_LT(e.max, 6 * kSigma);
}

// The plane lies on the box's mid-plane z = 0.5: by their feet, points fall into the four
// octants above it (or below, by rounding) whatever their noise, and each mean is ~0; by the
// points themselves the octants above would hold +0.8 sigma and those below -0.8 sigma.
TEST(PointErrors, OctantsFollowThePointsFeetNotTheirNoise) {
  const io::PointCloud cloud = noisy_plane(40000);
  const reconstruction::PointErrors e =
      reconstruction::point_errors(plane_fit(0.5 + 1e-9), kUnitCube, cloud, all_points(cloud));
  for (std::size_t b = 0; b < 4; ++b) EXPECT_EQ(e.octant_count[b], 0u) << "octant " << b;
  for (std::size_t b = 4; b < 8; ++b) {
    EXPECT_GT(e.octant_count[b], 9000u) << "octant " << b;
    EXPECT_LT(std::abs(e.octant_sum[b] / double(e.octant_count[b])), 0.05 * kSigma)
        << "octant " << b;
  }
  EXPECT_TRUE(reconstruction::at_noise_floor(e, kSigma, 0.0003));
}

TEST(PointErrors, NoiseFloorNeedsTheNoiseAndNoSystematicMisfit) {
  const io::PointCloud cloud = noisy_plane(40000);
  const std::vector<std::uint32_t> ids = all_points(cloud);
  const auto errors = [&](double height) {
    return reconstruction::point_errors(plane_fit(height), kUnitCube, cloud, ids);
  };
  EXPECT_FALSE(reconstruction::at_noise_floor(errors(0.5), 0.0, 0.0003)) << "no noise, no floor";
  EXPECT_FALSE(reconstruction::at_noise_floor(errors(0.5), 0.5 * kSigma, 0.0003))
      << "RMS over 1.5x the noise";
  // Offset by 0.5 sigma: RMS 1.12 sigma passes, but every octant's mean is 0.5 sigma = 1e-3,
  // over both eps / 2 and 1.5 standard errors (1.5e-5 for 10,000 points).
  EXPECT_FALSE(reconstruction::at_noise_floor(errors(0.5 + 0.5 * kSigma), kSigma, 0.0003));
  // The same offset within a coarse --error: eps / 2 tolerates it.
  EXPECT_TRUE(reconstruction::at_noise_floor(errors(0.5 + 0.5 * kSigma), kSigma, 0.004));
}

// fits_within: every point strictly within the bound, decided at the first one beyond it.
TEST(FitsWithin, IsWhetherTheFarthestPointIsInsideTheBound) {
  io::PointCloud cloud;
  for (double z : {0.5, 0.51, 0.47, 0.52}) test::add_point(cloud, {0.3, 0.6, z}, {0, 0, 1});
  const std::vector<std::uint32_t> ids = all_points(cloud);
  const reconstruction::QuadricFit fit = plane_fit(0.5);
  EXPECT_TRUE(reconstruction::fits_within(fit, cloud, ids, 0.0301));
  EXPECT_FALSE(reconstruction::fits_within(fit, cloud, ids, 0.0299));
  EXPECT_FALSE(reconstruction::fits_within(fit, cloud, std::span(ids).first(3), 0.0299));
  EXPECT_TRUE(reconstruction::fits_within(fit, cloud, std::span(ids).first(2), 0.0299));
  EXPECT_TRUE(reconstruction::fits_within(fit, cloud, {}, 0.0));
}

}  // namespace
}  // namespace quadrics
