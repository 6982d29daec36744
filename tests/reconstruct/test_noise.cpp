// The noise estimate and the noise floor: a noisy cloud stops refining at its noise instead of
// running to the depth limit, and a clean one is not stopped by it.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "reconstruct/noise.hpp"
#include "reconstruct/reconstruct.hpp"
#include "synthetic.hpp"

namespace quadrics {
namespace {

// The torus of radii 0.35 and 0.12 about (0.5, 0.5, 0.5), n points, Gaussian noise of
// standard deviation sigma along the exact normals.
io::PointCloud noisy_torus(std::size_t n, double sigma, std::uint64_t seed) {
  io::PointCloud cloud = test::sample_torus(0.35, 0.12, n, seed);
  std::mt19937_64 rng(seed + 1);
  std::normal_distribution<double> noise(0.0, sigma);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const double e = noise(rng);
    cloud.x[i] += float(e * cloud.nx[i]), cloud.y[i] += float(e * cloud.ny[i]);
    cloud.z[i] += float(e * cloud.nz[i]);
  }
  return cloud;
}

TEST(Noise, EstimateMatchesTheNoiseAndIgnoresCurvature) {
  for (const double sigma : {0.001, 0.003}) {
    const io::PointCloud cloud = noisy_torus(200000, sigma, 3);
    const reconstruction::PointIndex index(cloud);
    EXPECT_NEAR(reconstruction::estimate_noise(cloud, index), sigma, 0.2 * sigma);
  }
  // Clean and sparse: the tube's curvature (radius 0.12) is fitted, not taken for noise.
  const io::PointCloud clean = test::sample_torus(0.35, 0.12, 20000, 4);
  const reconstruction::PointIndex index(clean);
  EXPECT_LT(reconstruction::estimate_noise(clean, index), 1e-4);
}

TEST(Noise, NoisyCloudStopsAtItsNoiseNotAtTheDepthLimit) {
  // sigma 0.001 of the diagonal (~1.3) against --error 0.0003: no max error can get there.
  core::ReconstructOptions options;
  options.error = 0.0003;
  reconstruction::ReconstructStats stats;
  const core::Model model =
      reconstruction::reconstruct(noisy_torus(200000, 0.0013, 5), options, &stats);
  EXPECT_NEAR(stats.noise, 0.001, 0.0002);
  EXPECT_GT(stats.noise_floor_leaves, stats.leaves / 2);
  EXPECT_LT(stats.leaves_at_max_depth, stats.leaves / 20);  // issue 13: < 5%
  EXPECT_LT(stats.depth_reached, options.max_depth);
}

// options.noise replaces the estimate: 0 turns the floor off (the cloud refines on, past the
// noise), a given level is the one the floor uses and --stats reports.
TEST(Noise, GivenNoiseReplacesTheEstimate) {
  const io::PointCloud cloud = noisy_torus(60000, 0.0013, 5);
  core::ReconstructOptions options;
  options.error = 0.0003;
  options.max_depth = 18;  // keeps the floorless run short
  reconstruction::ReconstructStats estimated, off, given;
  reconstruction::reconstruct(cloud, options, &estimated);
  options.noise = 0.0;
  reconstruction::reconstruct(cloud, options, &off);
  options.noise = 0.002;
  reconstruction::reconstruct(cloud, options, &given);
  EXPECT_GT(estimated.noise_floor_leaves, estimated.leaves / 2);
  EXPECT_EQ(off.noise, 0.0);
  EXPECT_EQ(off.noise_floor_leaves, 0u);
  // Without the floor the max error drives refinement to the (here shallow) depth limit.
  EXPECT_GT(off.leaves, estimated.leaves * 5 / 4);
  EXPECT_GT(off.leaves_at_max_depth, off.leaves / 4)
      << off.leaves_at_max_depth << " of " << off.leaves << "; with the floor "
      << estimated.leaves_at_max_depth << " of " << estimated.leaves;
  EXPECT_LT(estimated.leaves_at_max_depth, estimated.leaves / 20)
      << off.leaves_at_max_depth << " of " << off.leaves << "; with the floor "
      << estimated.leaves_at_max_depth << " of " << estimated.leaves;
  EXPECT_NEAR(given.noise, 0.002, 1e-12);
  EXPECT_GT(given.noise_floor_leaves, given.leaves / 2) << given.leaves << " leaves";
  EXPECT_LE(given.leaves, estimated.leaves);  // a higher floor stops sooner
}

// The flat kernel (Epanechnikov) is the default where the noise is above --error, and only the
// default: a given kernel is kept, and the model records the one used.
TEST(Noise, NoisyCloudsTakeTheEpanechnikovKernelUnlessOneIsGiven) {
  core::ReconstructOptions options;
  options.error = 0.0003;
  options.max_depth = 8;
  const io::PointCloud noisy = noisy_torus(60000, 0.0013, 5);
  EXPECT_EQ(reconstruction::reconstruct(noisy, options).options.kernel,
            core::WeightKernel::Epanechnikov);
  EXPECT_EQ(reconstruction::reconstruct(test::sample_torus(0.35, 0.12, 60000, 11), options)
                .options.kernel,
            core::WeightKernel::BSpline);
  // Noise (0.001) between half of --error and --error: slopes, but the B-spline.
  options.error = 0.0015;
  EXPECT_EQ(reconstruction::reconstruct(noisy, options).options.kernel,
            core::WeightKernel::BSpline);
  options.kernel = core::WeightKernel::Gaussian;
  EXPECT_EQ(reconstruction::reconstruct(noisy, options).options.kernel,
            core::WeightKernel::Gaussian);
}

// The support radius: 0.55 of the cell's diagonal on a clean cloud, 0.75 where the noise is
// above a quarter of --error, a given one kept; the model records the one used, and the fit
// uses it (a given 0.55 on the noisy cloud gives other quadrics than its default 0.75).
TEST(Noise, NoisyCloudsTakeTheWiderSupportUnlessOneIsGiven) {
  core::ReconstructOptions options;
  options.error = 0.0015;
  options.max_depth = 8;
  const io::PointCloud noisy = noisy_torus(60000, 0.0013, 5);
  const io::PointCloud clean = test::sample_torus(0.35, 0.12, 60000, 11);
  const core::Model noisy_default = reconstruction::reconstruct(noisy, options);
  EXPECT_EQ(noisy_default.options.alpha, 0.75);
  EXPECT_EQ(reconstruction::reconstruct(clean, options).options.alpha, 0.55);
  options.alpha = 0.55;
  const core::Model noisy_given = reconstruction::reconstruct(noisy, options);
  EXPECT_EQ(noisy_given.options.alpha, 0.55);
  const auto coefficients = [](const core::Model& m) {
    std::vector<double> c;
    for (const core::LeafCell& leaf : m.cells())
      c.insert(c.end(), leaf.surface.quadric.c.begin(), leaf.surface.quadric.c.end());
    return c;
  };
  EXPECT_NE(coefficients(noisy_given), coefficients(noisy_default));
}

TEST(Noise, CleanCloudIsNotStoppedByTheFloor) {
  core::ReconstructOptions options;
  options.error = 0.0005;
  reconstruction::ReconstructStats stats;
  reconstruction::reconstruct(test::sample_torus(0.35, 0.12, 60000, 11), options, &stats);
  EXPECT_EQ(stats.noise_floor_leaves, 0u);
}

}  // namespace
}  // namespace quadrics
