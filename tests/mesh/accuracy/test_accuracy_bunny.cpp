// The reconstruction's accuracy against the ground truth, both ways (issue 13's floors): 1M
// area-uniform samples of bunny00, default options, the blended surface polygonized and
// compared with the mesh by exact point-to-triangle distances. A quadric sheet with no data
// near it (what the two-sided error rejects) shows in the mesh -> truth maximum.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "io/triangle_mesh.hpp"
#include "mesh/mesh_distance.hpp"
#include "mesh/polygonize.hpp"
#include "mesh/sampler.hpp"
#include "reconstruct/reconstruct.hpp"

namespace quadrics {
namespace {

mesh::DistanceSummary one_way(const io::TriangleMesh& from, const io::TriangleMesh& to) {
  const mesh::MeshDistance distance(to);
  const io::PointCloud samples = mesh::sample_mesh(from, {200000, 0.0, 7});
  return mesh::summarize_distances(distance, samples.x, samples.y, samples.z);
}

TEST(AccuracyBunny, DefaultsStayCloseToTheTruthBothWays) {
  const io::TriangleMesh truth = io::read_mesh(QUADRICS_DATA_DIR "/meshes/bunny00.off");
  reconstruction::ReconstructStats stats;
  const core::Model model =
      reconstruction::reconstruct(mesh::sample_mesh(truth, {1000000, 0.0, 1}), {}, &stats);
  // A smooth scan gets a handful of sharp-feature cells at most (measured 2 edges of 7302).
  std::printf("edge %zu, corner %zu of %zu functions\n", stats.edge, stats.corner, stats.leaves);
  EXPECT_LE(stats.edge + stats.corner, 10u);
  const io::TriangleMesh surface = mesh::polygonize_model(model, std::nullopt);
  const double diagonal = mesh::vertex_box_diagonal(truth);
  const mesh::DistanceSummary forward = one_way(surface, truth);
  const mesh::DistanceSummary backward = one_way(truth, surface);
  // Before the two-sided error: 1.9e-2 mesh -> truth (quadric sheets away from the data);
  // Chamfer 2.4e-4 at the former default --error 0.001. Issue 13: Hausdorff <= 1.5e-3.
  std::printf("mesh -> truth max %.3e, truth -> mesh max %.3e, chamfer %.3e\n",
              forward.max / diagonal, backward.max / diagonal,
              0.5 * (forward.mean + backward.mean) / diagonal);
  // Measured 4.5e-4 both ways and Chamfer 4.7e-5. Without the two-sided error's comparison of
  // G with the points' signed distance (side_error) the maximum was 1.4e-3; without a band
  // sample's distance across the surface (surface_error) Chamfer was 5.2e-5.
  EXPECT_LT(forward.max / diagonal, 1.0e-3);
  EXPECT_LT(backward.max / diagonal, 1.0e-3);
  EXPECT_LT(0.5 * (forward.mean + backward.mean) / diagonal, 5.0e-5);
}

// At --error 1e-4 leaves come down to the point spacing and some empty leaves lie across the
// surface layer: before fillers took their signs from local votes (empty_fill.hpp), such a chain
// joined the inside to the outside and a second, outer shell appeared (Chamfer 5.9e-3).
TEST(AccuracyBunny, FineErrorKeepsOneShell) {
  const io::TriangleMesh truth = io::read_mesh(QUADRICS_DATA_DIR "/meshes/bunny00.off");
  core::ReconstructOptions options;
  options.error = 1e-4;
  const core::Model model =
      reconstruction::reconstruct(mesh::sample_mesh(truth, {1000000, 0.0, 1}), options);
  const io::TriangleMesh surface = mesh::polygonize_model(model, std::nullopt);
  const double diagonal = mesh::vertex_box_diagonal(truth);
  const mesh::DistanceSummary forward = one_way(surface, truth);
  const mesh::DistanceSummary backward = one_way(truth, surface);
  std::printf("mesh -> truth max %.3e mean %.3e, truth -> mesh max %.3e mean %.3e\n",
              forward.max / diagonal, forward.mean / diagonal, backward.max / diagonal,
              backward.mean / diagonal);
  EXPECT_LT(forward.mean / diagonal, 5e-5);
  // A second shell lies far beyond this. The largest distances are a few vertices of caps off
  // the tip of an ear (up to 3.1e-3 of the diagonal in the exported mesh, before and after the
  // clean default --alpha 0.55), which these samples may or may not meet (measured 1.5e-3).
  EXPECT_LT(forward.max / diagonal, 4e-3);
  EXPECT_LT(backward.mean / diagonal, 5e-5);
}

}  // namespace
}  // namespace quadrics
