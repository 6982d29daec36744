// The bunny reconstruction against its ground-truth mesh, rendered from 6 views with the same
// cameras: the coverage must agree (holes + extras below 1% of the mesh's covered pixels).
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>

#include "mesh/sampler.hpp"
#include "reconstruct/normals.hpp"
#include "reconstruct/reconstruct.hpp"
#include "renderer/compare.hpp"
#include "renderer/embree_tracer.hpp"
#include "renderer/render.hpp"

namespace quadrics {
namespace {

constexpr std::size_t kPoints = 1000000;  // as scenes/demo.sh
constexpr double kError = 0.001;
constexpr int kSize = 384;

const std::filesystem::path kMesh =
    std::filesystem::path(QUADRICS_DATA_DIR) / "meshes" / "bunny00.off";

renderer::ImageFile draw(const renderer::World& world, const renderer::CameraDesc& desc) {
  const renderer::EmbreeTracer tracer(world, 16, 0);
  const renderer::Camera camera(desc, kSize, kSize);
  const renderer::Lighting lighting = make_lighting(renderer::SceneDesc{}, camera, world.bounds);
  renderer::RenderOptions o;
  o.width = o.height = kSize;
  o.spp = 1;
  o.progress = false;
  renderer::RenderStats stats;
  renderer::ImageFile f;
  f.fb = renderer::render(world, tracer, camera, lighting, o, stats);
  f.has_alpha = f.has_normal = f.has_aovs = true;
  return f;
}

renderer::World world_of(const core::Model& model, const std::string& tag, bool blend = true) {
  const auto qsm = std::filesystem::temp_directory_path() /
                   ("quadrics_bunny_views_" + tag + std::to_string(::getpid()) + ".qsm");
  core::save_model(qsm, model);
  renderer::WorldOptions options;
  options.blend = blend;
  renderer::World world = renderer::load_world(renderer::scene_for_input(qsm), options);
  std::filesystem::remove(qsm);
  return world;
}

// Axis view v (0..5: +x -x +y -y +z -z) of the bounds, framed so the bounding sphere fits.
renderer::CameraDesc axis_view(const Box3& b, int v) {
  const double distance = 1.05 * 0.5 * b.size().norm() / std::sin(20 * M_PI / 180);
  const Vec3 dirs[6] = {Vec3::UnitX(),  -Vec3::UnitX(), Vec3::UnitY(),
                        -Vec3::UnitY(), Vec3::UnitZ(),  -Vec3::UnitZ()};
  renderer::CameraDesc c;
  c.look_at = b.center();
  c.eye = b.center() + distance * dirs[v];
  c.up = std::abs(dirs[v].y()) > 0.5 ? Vec3::UnitZ() : Vec3::UnitY();
  return c;
}

double disagreement(const renderer::World& a, const renderer::World& truth,
                    const renderer::CameraDesc& c) {
  const renderer::CompareResult r = renderer::compare_images(draw(a, c), draw(truth, c));
  return r.hole_fraction + r.extra_fraction;
}

// Issue 6: a normal-less cloud, with normals estimated and oriented, reconstructs to within one
// percentage point of the coverage disagreement of the same cloud with exact normals.
TEST(BunnyViews, EstimatedNormalsCoverAsWellAsExactNormals) {
  ASSERT_TRUE(std::filesystem::exists(kMesh)) << kMesh << " missing: run scenes/fetch-data.sh";
  const io::TriangleMesh mesh = io::read_mesh(kMesh);
  mesh::SampleOptions so;
  so.count = 100000;
  so.seed = 3;
  const io::PointCloud exact = sample_mesh(mesh, so);
  io::PointCloud bare = exact;
  bare.nx.clear(), bare.ny.clear(), bare.nz.clear();
  reconstruction::estimate_normals(bare, reconstruction::NormalOptions{});
  core::ReconstructOptions ro;
  ro.error = kError;
  const renderer::World from_exact = world_of(reconstruction::reconstruct(exact, ro), "exact");
  const renderer::World from_estimated =
      world_of(reconstruction::reconstruct(std::move(bare), ro), "estimated");
  const renderer::World truth = renderer::load_world(renderer::scene_for_input(kMesh), {});
  for (int v = 0; v < 6; ++v) {
    const renderer::CameraDesc c = axis_view(truth.bounds, v);
    const double with_exact = disagreement(from_exact, truth, c);
    const double with_estimated = disagreement(from_estimated, truth, c);
    std::printf("view %d: disagreement exact normals %.4f%%, estimated normals %.4f%%\n", v,
                100 * with_exact, 100 * with_estimated);
    EXPECT_LT(with_estimated, with_exact + 0.01) << "view " << v;
  }
}

TEST(BunnyViews, ReconstructionCoversTheSamePixelsAsTheMesh) {
  ASSERT_TRUE(std::filesystem::exists(kMesh)) << kMesh << " missing: run scenes/fetch-data.sh";
  const io::TriangleMesh mesh = io::read_mesh(kMesh);
  mesh::SampleOptions so;
  so.count = kPoints;
  so.seed = 1;
  core::ReconstructOptions ro;
  ro.error = kError;
  const core::Model model = reconstruction::reconstruct(sample_mesh(mesh, so), ro);
  const renderer::World quadrics = world_of(model, "blended");
  const renderer::World truth = renderer::load_world(renderer::scene_for_input(kMesh), {});
  // Each cell's quadric clipped to its box, shaded with its own gradient (--no-blend).
  const renderer::World flat = world_of(model, "clipped", /*blend=*/false);
  const char* names[6] = {"+x", "-x", "+y", "-y", "+z", "-z"};
  for (int v = 0; v < 6; ++v) {
    const renderer::CameraDesc c = axis_view(truth.bounds, v);
    const renderer::ImageFile reference = draw(truth, c);
    const renderer::CompareResult r = compare_images(draw(quadrics, c), reference);
    const renderer::CompareResult r_flat = compare_images(draw(flat, c), reference);
    std::printf("view %s: mean normal angle to the mesh %.2f deg blended, %.2f deg unblended\n",
                names[v], r.mean_normal_angle, r_flat.mean_normal_angle);
    // The continuous surface's normals are closer to the mesh's than the clipped pieces'
    // (measured 1.53-1.94 deg against 2.61-2.93 at 384 px), and under issue 12's floor of 2.5.
    EXPECT_LT(r.mean_normal_angle, r_flat.mean_normal_angle - 0.8) << names[v];
    EXPECT_LT(r.mean_normal_angle, 2.5) << names[v];
    const double disagreement = r.hole_fraction + r.extra_fraction;
    std::printf(
        "view %s: covered %zu px, holes %zu (%.4f%%), extras %zu (%.4f%%), mean normal angle %.2f "
        "deg\n",
        names[v], r.covered_b, r.holes, 100 * r.hole_fraction, r.extras, 100 * r.extra_fraction,
        r.mean_normal_angle);
    RecordProperty(std::string("disagreement_") + names[v], std::to_string(disagreement));
    EXPECT_GT(r.covered_b, std::size_t(kSize * kSize / 10)) << names[v];
    // Silhouette pixels where the fit lies inside or outside the mesh (measured 0.11-0.21%,
    // above issue 12's floor of 0.1%).
    EXPECT_LT(disagreement, 0.003) << "view " << names[v];
  }
}

}  // namespace
}  // namespace quadrics
