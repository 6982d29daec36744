#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <functional>
#include <random>
#include <stdexcept>
#include <vector>

#include "reconstruct/fit.hpp"
#include "reconstruct/reconstruct.hpp"
#include "synthetic.hpp"

namespace quadrics {
namespace {

bool finite(const core::Quadric& q) {
  for (double c : q.c)
    if (!std::isfinite(c)) return false;
  return true;
}

// Structural invariants every model must satisfy.
void expect_well_formed(const core::Model& model) {
  ASSERT_FALSE(model.nodes.empty());
  EXPECT_EQ(model.nodes[0].point_count, model.point_count);
  std::size_t non_empty_leaves = 0;
  for (std::size_t i = 0; i < model.nodes.size(); ++i) {
    const core::TreeNode& n = model.nodes[i];
    EXPECT_TRUE(finite(n.surface.quadric)) << "node " << i;
    EXPECT_TRUE(std::isfinite(n.error) && n.error >= 0) << "node " << i;
    EXPECT_TRUE(std::isfinite(n.surface.frame.inv_scale) && n.surface.frame.inv_scale > 0)
        << "node " << i;
    EXPECT_EQ(n.surface.kind == core::CellKind::Empty, n.point_count == 0) << "node " << i;
    EXPECT_EQ(n.has_fit(), n.surface.kind != core::CellKind::Empty) << "node " << i;
    if (n.is_leaf()) {
      non_empty_leaves += n.surface.kind != core::CellKind::Empty;
      continue;
    }
    ASSERT_GT(n.first_child, i);
    ASSERT_LT(n.first_child + 1, model.nodes.size());
    const core::TreeNode& a = model.nodes[n.first_child];
    const core::TreeNode& b = model.nodes[n.first_child + 1];
    EXPECT_EQ(a.point_count + b.point_count, n.point_count);
    EXPECT_EQ(a.depth, n.depth + 1);
    EXPECT_DOUBLE_EQ(a.box().hi[n.split_axis], n.split);
    EXPECT_DOUBLE_EQ(b.box().lo[n.split_axis], n.split);
    EXPECT_TRUE(n.box().contains(a.box()) && n.box().contains(b.box()));
  }
  // The finest cut is every non-empty leaf, each its node's clipped quadric.
  const std::vector<core::LeafCell> leaves = model.cells();
  EXPECT_EQ(leaves.size(), non_empty_leaves);
  for (const core::LeafCell& leaf : leaves) {
    ASSERT_LT(leaf.node, model.nodes.size());
    const core::TreeNode& n = model.nodes[leaf.node];
    EXPECT_TRUE(n.is_leaf());
    EXPECT_EQ(leaf.surface.kind, n.surface.kind);
    EXPECT_NE(leaf.surface.kind, core::CellKind::Empty);
    EXPECT_EQ(std::memcmp(&leaf.surface.quadric, &n.surface.quadric, sizeof(core::Quadric)), 0);
    EXPECT_TRUE(leaf.surface.same_bits(n.surface));
  }
  // And the model passes the file validation (tree shape, boxes, leaf records vs nodes). A cloud
  // without extent (a single point, or coincident ones) has diagonal 0, which the format refuses.
  if (model.diagonal > 0) {
    EXPECT_NO_THROW(
        core::parse_model(core::serialize_model(model, "reconstructed.qsm"), "reconstructed.qsm"));
  }
}

// The leaf holding normalized point p (descending by the split planes, as the tree was built).
const core::TreeNode& leaf_at(const core::Model& model, const Vec3& p) {
  const core::TreeNode* n = &model.nodes[0];
  while (!n->is_leaf()) n = &model.nodes[n->first_child + (p[n->split_axis] < n->split ? 0 : 1)];
  return *n;
}

io::PointCloud torus_cloud() { return test::sample_torus(0.35, 0.12, 60000, 11); }

TEST(Reconstruct, TorusSplitsUntilEveryLeafMeetsTheErrorOrTheDepthLimit) {
  core::ReconstructOptions options;
  options.error = 0.0005;
  options.max_depth = 14;
  reconstruction::ReconstructStats stats;
  const core::Model model = reconstruct(torus_cloud(), options, &stats);
  expect_well_formed(model);
  EXPECT_GT(model.cells().size(), 20u);
  const double eps = options.error * model.diagonal;
  for (const core::TreeNode& n : model.nodes) {
    if (!n.is_leaf() || n.surface.kind == core::CellKind::Empty) continue;
    EXPECT_TRUE(n.error <= eps || n.depth == options.max_depth || n.point_count < 2)
        << "leaf error " << n.error << " at depth " << int(n.depth);
  }
  // Inner nodes really exceeded the threshold (otherwise they would be leaves).
  for (const core::TreeNode& n : model.nodes)
    if (!n.is_leaf()) {
      EXPECT_GT(n.error, eps);
    }
  EXPECT_EQ(stats.leaves, model.cells().size());
  EXPECT_EQ(stats.general + stats.bivariate, stats.leaves);
  EXPECT_EQ(stats.nodes, model.nodes.size());
  EXPECT_LE(stats.depth_reached, options.max_depth);
}

// A general quadric is judged on the cell's own points, so a leaf takes one only when it holds
// at least --min-points of them (try_general_quadric: a max error over a few points says nothing
// of the quadric's sheets between them). A sparse torus has curved leaves on both sides of the
// guard.
TEST(Reconstruct, GeneralQuadricsOnlyInLeavesWithMinPointsOwnPoints) {
  core::ReconstructOptions options;
  options.error = 0.0005;
  options.max_depth = 14;
  options.min_points = 40;
  // MPU's support (the noisy default): at the clean default of 0.55, no support of this sparse
  // torus spans the normals of a general fit.
  options.alpha = 0.75;
  const core::Model model =
      reconstruction::reconstruct(test::sample_torus(0.35, 0.12, 6000, 3), options);
  std::size_t general = 0, small = 0;
  for (const core::LeafCell& leaf : model.cells()) {
    const std::uint32_t points = model.nodes[leaf.node].point_count;
    if (leaf.surface.kind == core::CellKind::General) {
      ++general;
      EXPECT_GE(points, options.min_points) << "leaf " << leaf.node;
    }
    small += points < options.min_points;
  }
  EXPECT_GT(general, 0u);
  EXPECT_GT(small, 0u);
}

TEST(Reconstruct, NoisyTorusStaysWithinHalfAPercentOfCleanSamples) {
  io::PointCloud cloud = torus_cloud();
  const double diagonal = std::sqrt(2 * 0.94 * 0.94 + 0.24 * 0.24);
  std::mt19937_64 rng(12);
  std::normal_distribution<double> noise(0.0, 0.001 * diagonal);
  for (std::size_t i = 0; i < cloud.size(); ++i)
    cloud.x[i] += float(noise(rng)), cloud.y[i] += float(noise(rng)),
        cloud.z[i] += float(noise(rng));
  core::ReconstructOptions options;
  options.error = 0.003;
  const core::Model model = reconstruction::reconstruct(cloud, options);
  expect_well_formed(model);
  const io::PointCloud clean = test::sample_torus(0.35, 0.12, 5000, 13);
  double worst = 0;
  for (std::size_t i = 0; i < clean.size(); ++i) {
    const Vec3 p = test::to_normalized(model, clean.point(i));
    const core::TreeNode& leaf = leaf_at(model, p);
    ASSERT_NE(leaf.surface.kind, core::CellKind::Empty);
    worst = std::max(worst, leaf.surface.taubin_distance(p) / model.diagonal);
  }
  EXPECT_LT(worst, 0.005);
}

TEST(Reconstruct, GradientPointsOutwardInEveryLeaf) {
  core::ReconstructOptions options;
  options.error = 0.002;
  const io::PointCloud cloud = torus_cloud();
  const core::Model model = reconstruction::reconstruct(cloud, options);
  std::size_t wrong = 0, checked = 0;
  for (std::size_t i = 0; i < cloud.size(); i += 7) {
    const Vec3 p = test::to_normalized(model, cloud.point(i));
    const core::TreeNode& leaf = leaf_at(model, p);
    const Vec3 g = leaf.surface.gradient(p);
    const Vec3 n = cloud.normal(i);
    wrong += g[0] * n[0] + g[1] * n[1] + g[2] * n[2] <= 0;
    ++checked;
  }
  EXPECT_EQ(wrong, 0u) << "of " << checked;
}

// Bitwise comparison of every field (padding excluded).
template <class T>
bool same_bits(const T& a, const T& b) {
  return std::memcmp(&a, &b, sizeof(T)) == 0;
}
bool same_surface(const core::ClippedQuadric& a, const core::ClippedQuadric& b) {
  return same_bits(a.box.lo, b.box.lo) && same_bits(a.box.hi, b.box.hi) &&
         same_bits(a.frame.center, b.frame.center) &&
         same_bits(a.frame.inv_scale, b.frame.inv_scale) && same_bits(a.quadric, b.quadric) &&
         a.kind == b.kind;
}
bool same_node(const core::TreeNode& a, const core::TreeNode& b) {
  return same_surface(a.surface, b.surface) && same_bits(a.error, b.error) &&
         a.point_count == b.point_count && a.first_child == b.first_child &&
         a.split_axis == b.split_axis && a.depth == b.depth && same_bits(a.split, b.split);
}

core::Model reconstruct_with_threads(int threads, const io::PointCloud& cloud,
                                     const core::ReconstructOptions& options) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
  return reconstruction::reconstruct(cloud, options);
}

TEST(Reconstruct, BitIdenticalForOneAndTwoThreads) {
  const io::PointCloud cloud = test::sample_torus(0.35, 0.12, 15000, 17);
  for (core::SplitRule split : {core::SplitRule::Median, core::SplitRule::PointMedian}) {
    core::ReconstructOptions options;
    options.error = 0.001;
    options.split = split;
    const core::Model one = reconstruct_with_threads(1, cloud, options);
    const core::Model two = reconstruct_with_threads(2, cloud, options);
    expect_well_formed(two);
    ASSERT_EQ(one.nodes.size(), two.nodes.size());
    const std::vector<core::LeafCell> one_leaves = one.cells(), two_leaves = two.cells();
    ASSERT_EQ(one_leaves.size(), two_leaves.size());
    for (std::size_t i = 0; i < one.nodes.size(); ++i)
      ASSERT_TRUE(same_node(one.nodes[i], two.nodes[i])) << "node " << i;
    for (std::size_t i = 0; i < one_leaves.size(); ++i) {
      ASSERT_TRUE(same_surface(one_leaves[i].surface, two_leaves[i].surface)) << "leaf " << i;
      ASSERT_EQ(one_leaves[i].node, two_leaves[i].node);
    }
    EXPECT_TRUE(same_bits(one.transform.scale(), two.transform.scale()));
    EXPECT_TRUE(same_bits(one.transform.inv_scale(), two.transform.inv_scale()));
    EXPECT_TRUE(same_bits(one.transform.offset(), two.transform.offset()));
    // The saved file images, byte for byte.
    EXPECT_EQ(core::serialize_model(one, "one"), serialize_model(two, "two"));
  }
}

TEST(Reconstruct, KernelsAndSplitRulesAllMeetTheThreshold) {
  const io::PointCloud cloud = test::sample_torus(0.35, 0.12, 8000, 21);
  for (core::WeightKernel kernel : {core::WeightKernel::BSpline, core::WeightKernel::Gaussian,
                                    core::WeightKernel::Linear, core::WeightKernel::Epanechnikov})
    for (core::SplitRule split : {core::SplitRule::Median, core::SplitRule::PointMedian}) {
      core::ReconstructOptions options;
      options.error = 0.002;
      options.kernel = kernel;
      options.split = split;
      const core::Model model = reconstruction::reconstruct(cloud, options);
      expect_well_formed(model);
      for (const core::TreeNode& n : model.nodes) {
        if (!n.is_leaf() || n.surface.kind == core::CellKind::Empty) continue;
        EXPECT_TRUE(n.error <= options.error * model.diagonal || n.depth == options.max_depth ||
                    n.point_count < 2);
      }
    }
}

TEST(Reconstruct, NormalizesIntoTheUnitCube) {
  io::PointCloud cloud = test::sample_ellipsoid({{10, -20, 30}, {4, 2, 1}}, 3000, 5);
  core::ReconstructOptions options;
  options.error = 0.01;
  const core::Model model = reconstruction::reconstruct(cloud, options);
  // 3000 random samples nearly reach the ellipsoid's extremes.
  EXPECT_NEAR(model.transform.scale(), 8, 0.02);
  EXPECT_NEAR(model.diagonal, std::sqrt(1 + 0.25 + 0.0625), 0.01);
  EXPECT_EQ(model.point_count, cloud.size());
  for (std::size_t i = 0; i < cloud.size(); i += 11) {
    const Vec3 p = test::to_normalized(model, cloud.point(i));
    for (double c : p) {
      EXPECT_GE(c, -1e-6);
      EXPECT_LE(c, 1 + 1e-6);
    }
  }
}

void expect_finite_model(const io::PointCloud& cloud) {
  core::ReconstructOptions options;
  options.error = 0.0001;
  options.max_depth = 12;
  const core::Model model = reconstruction::reconstruct(cloud, options);
  expect_well_formed(model);
  EXPECT_FALSE(model.cells().empty());
  EXPECT_TRUE(std::isfinite(model.diagonal));
  EXPECT_TRUE(std::isfinite(model.transform.scale()) && model.transform.scale() > 0);
}

TEST(Degenerate, CollinearPoints) {
  io::PointCloud cloud;
  for (int i = 0; i < 200; ++i) test::add_point(cloud, {0.01 * i, 0, 0}, {0, 0, 1});
  expect_finite_model(cloud);
}

TEST(Degenerate, SinglePoint) {
  io::PointCloud cloud;
  test::add_point(cloud, {1, 2, 3}, {0, 1, 0});
  expect_finite_model(cloud);
}

TEST(Degenerate, DuplicatePoints) {
  io::PointCloud cloud;
  for (int i = 0; i < 100; ++i) test::add_point(cloud, {1, 2, 3}, {0, 0, 1});
  for (int i = 0; i < 100; ++i) test::add_point(cloud, {2, 2, 3}, {1, 0, 0});
  expect_finite_model(cloud);
}

TEST(Degenerate, TinyClouds) {
  for (int n = 2; n <= 16; n += 7) {
    const io::PointCloud cloud = test::sample_ellipsoid({{0, 0, 0}, {1, 1, 1}}, std::size_t(n), 7);
    expect_finite_model(cloud);
  }
}

TEST(Degenerate, OpposingNormalsOnOnePlane) {
  io::PointCloud cloud;
  for (int i = 0; i < 50; ++i) {
    test::add_point(cloud, {0.02 * i, 0.01 * (i % 5), 0}, {0, 0, 1});
    test::add_point(cloud, {0.02 * i, 0.01 * (i % 5), 0}, {0, 0, -1});
  }
  expect_finite_model(cloud);
}

TEST(Degenerate, ClearErrors) {
  core::ReconstructOptions options;
  EXPECT_THROW(reconstruction::reconstruct(io::PointCloud{}, options), std::runtime_error);
  io::PointCloud no_normals;
  no_normals.x = {0, 1}, no_normals.y = {0, 1}, no_normals.z = {0, 1};
  EXPECT_THROW(reconstruction::reconstruct(no_normals, options), std::runtime_error);
  io::PointCloud nan;
  test::add_point(nan, {0, 0, 0}, {0, 0, 1});
  test::add_point(nan, {1, 1, 1}, {0, 0, 1});
  nan.y[1] = std::nanf("");
  EXPECT_THROW(reconstruction::reconstruct(nan, options), std::runtime_error);
  io::PointCloud ok;
  test::add_point(ok, {0, 0, 0}, {0, 0, 1});
  core::ReconstructOptions bad = options;
  bad.error = -1;
  EXPECT_THROW(reconstruction::reconstruct(ok, bad), std::runtime_error);
  bad = options;
  bad.alpha = 0;
  EXPECT_THROW(reconstruction::reconstruct(ok, bad), std::runtime_error);
  bad = options;
  bad.min_points = 0;
  EXPECT_THROW(reconstruction::reconstruct(ok, bad), std::runtime_error);
}

}  // namespace
}  // namespace quadrics
