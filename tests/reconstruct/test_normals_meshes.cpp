// Normals estimated on clouds sampled from the sample meshes (100k points, noise 0 and 0.1% of
// the diagonal), against the smooth surface normals (interpolated vertex normals) and the
// sampler's face normals.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <string>

#include "io/triangle_mesh.hpp"
#include "mesh/sampler.hpp"
#include "mesh_truth.hpp"
#include "reconstruct/normals.hpp"

namespace quadrics {
namespace {

struct Case {
  const char* mesh;
  double noise;                  // fraction of the bounding-box diagonal
  double max_mean_degrees;       // to the smooth normal: the floor
  double max_face_mean_degrees;  // to the face normal: limited by the mesh's own faceting
};

struct Outcome {
  double mean_degrees = 0;       // unoriented angle to the smooth surface normal
  double face_mean_degrees = 0;  // unoriented angle to the sample's face normal
  double flipped = 0;            // fraction facing against the smooth normal
  double face_flipped = 0;       // fraction facing against the face normal
  reconstruction::NormalReport report;
};

double degrees(double cosine) {
  return std::acos(std::min(1.0, std::abs(cosine))) * 180.0 / std::numbers::pi;
}

Outcome run(const Case& c) {
  const std::filesystem::path path = std::filesystem::path(QUADRICS_DATA_DIR) / "meshes" / c.mesh;
  if (!std::filesystem::exists(path))
    throw std::runtime_error(path.string() + ": missing (run scenes/fetch-data.sh)");
  mesh::SampleOptions options;
  options.count = 100000;
  options.noise = c.noise;
  options.seed = 7;
  const io::TriangleMesh mesh = io::read_mesh(path);
  const io::PointCloud truth = sample_mesh(mesh, options);
  const std::vector<Eigen::Vector3d> smooth = smooth_normals(mesh, truth);
  io::PointCloud cloud = truth;
  cloud.nx.clear(), cloud.ny.clear(), cloud.nz.clear();
  Outcome out;
  reconstruction::estimate_normals(cloud, {}, &out.report);
  std::size_t flipped = 0, face_flipped = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3d n(cloud.nx[i], cloud.ny[i], cloud.nz[i]);
    const double d = n.dot(smooth[i]);
    const double face = n.dot(Eigen::Vector3d(truth.nx[i], truth.ny[i], truth.nz[i]));
    flipped += d < 0.0;
    face_flipped += face < 0.0;
    out.mean_degrees += degrees(d);
    out.face_mean_degrees += degrees(face);
  }
  const double count = double(cloud.size());
  out.mean_degrees /= count, out.face_mean_degrees /= count;
  out.flipped = double(flipped) / count, out.face_flipped = double(face_flipped) / count;
  return out;
}

class MeshNormals : public ::testing::TestWithParam<Case> {};

TEST_P(MeshNormals, CloseToTrueNormalsAndConsistentlyOriented) {
  const Case c = GetParam();
  const Outcome out = run(c);
  std::printf(
      "%s noise %g: mean angle %.3f deg to smooth normals (%.3f to face normals), "
      "flipped %.4f%% (%.4f%% vs faces), disagreeing %.4f%%, components %zu, "
      "widened %zu, degenerate %zu\n",
      c.mesh, c.noise, out.mean_degrees, out.face_mean_degrees, 100.0 * out.flipped,
      100.0 * out.face_flipped, 100.0 * out.report.disagreement_fraction(), out.report.components,
      out.report.widened, out.report.degenerate);
  EXPECT_LT(out.mean_degrees, c.max_mean_degrees);
  EXPECT_LT(out.face_mean_degrees, c.max_face_mean_degrees);
  EXPECT_LT(out.flipped, 0.001);
  EXPECT_LT(out.face_flipped, 0.001);
  EXPECT_LT(out.report.disagreement_fraction(), 0.001);
  EXPECT_EQ(out.report.degenerate, 0u);
}

INSTANTIATE_TEST_SUITE_P(
    Meshes, MeshNormals,
    // bunny00 meets the floors against its face normals too; armadillo's faces are too coarse
    // for that (see mesh_truth.hpp), so its face bounds only guard against regressions.
    ::testing::Values(Case{"bunny00.off", 0.0, 5.0, 5.0}, Case{"bunny00.off", 0.001, 10.0, 10.0},
                      Case{"armadillo.off", 0.0, 5.0, 9.0},
                      Case{"armadillo.off", 0.001, 10.0, 13.0}),
    [](const auto& info) {
      std::string name = info.param.mesh;
      name = name.substr(0, name.find('.'));
      return name + (info.param.noise > 0 ? "_noisy" : "_exact");
    });

}  // namespace
}  // namespace quadrics
