// The bunny reconstruction against its ground-truth mesh, rendered from 6 views with the same
// cameras: the coverage must agree (holes + extras below 1% of the mesh's covered pixels).
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>

#include "reconstruct/reconstruct.hpp"
#include "reconstruct/sampler.hpp"
#include "renderer/compare.hpp"
#include "renderer/embree_tracer.hpp"
#include "renderer/render.hpp"

namespace quadrics {
namespace {

constexpr std::size_t kPoints = 1000000;  // as scenes/demo.sh
constexpr double kError = 0.001;
constexpr int kSize = 384;

const std::filesystem::path kMesh = std::filesystem::path(QUADRICS_DATA_DIR) / "meshes" / "bunny00.off";

ImageFile draw(const World& world, const CameraDesc& desc) {
  const EmbreeTracer tracer(world, 16, 0);
  const Camera camera(desc, kSize, kSize);
  const Lighting lighting = make_lighting(SceneDesc{}, camera, world.bounds);
  RenderOptions o;
  o.width = o.height = kSize;
  o.spp = 1;
  o.progress = false;
  RenderStats stats;
  ImageFile f;
  f.fb = render(world, tracer, camera, lighting, o, stats);
  f.has_alpha = f.has_normal = f.has_aovs = true;
  return f;
}

TEST(BunnyViews, ReconstructionCoversTheSamePixelsAsTheMesh) {
  ASSERT_TRUE(std::filesystem::exists(kMesh)) << kMesh << " missing: run scenes/fetch-data.sh";
  const TriangleMesh mesh = read_mesh(kMesh);
  SampleOptions so;
  so.count = kPoints;
  so.seed = 1;
  ReconstructOptions ro;
  ro.error = kError;
  const Model model = reconstruct(sample_mesh(mesh, so), ro);
  const auto qsm = std::filesystem::temp_directory_path() / ("quadrics_bunny_views_" + std::to_string(::getpid()) + ".qsm");
  save_model(qsm, model);
  const World quadrics = load_world(scene_for_input(qsm), {});
  std::filesystem::remove(qsm);
  const World truth = load_world(scene_for_input(kMesh), {});

  // Six axis views of the mesh's bounds, framed by the renderer's rule (sphere fits the view).
  const Bounds& b = truth.bounds;
  const double distance = 1.05 * 0.5 * b.diagonal().norm() / std::sin(20 * M_PI / 180);
  const Vec3 dirs[6] = {Vec3::UnitX(), -Vec3::UnitX(), Vec3::UnitY(), -Vec3::UnitY(), Vec3::UnitZ(), -Vec3::UnitZ()};
  const char* names[6] = {"+x", "-x", "+y", "-y", "+z", "-z"};
  for (int v = 0; v < 6; ++v) {
    CameraDesc c;
    c.look_at = b.center();
    c.eye = b.center() + distance * dirs[v];
    c.up = std::abs(dirs[v].y()) > 0.5 ? Vec3::UnitZ() : Vec3::UnitY();
    const CompareResult r = compare_images(draw(quadrics, c), draw(truth, c));
    const double disagreement = r.hole_fraction + r.extra_fraction;
    std::printf("view %s: covered %zu px, holes %zu (%.4f%%), extras %zu (%.4f%%), mean normal angle %.2f deg\n",
                names[v], r.covered_b, r.holes, 100 * r.hole_fraction, r.extras, 100 * r.extra_fraction,
                r.mean_normal_angle);
    RecordProperty(std::string("disagreement_") + names[v], std::to_string(disagreement));
    EXPECT_GT(r.covered_b, std::size_t(kSize * kSize / 10)) << names[v];
    EXPECT_LT(disagreement, 0.01) << "view " << names[v];
  }
}

}  // namespace
}  // namespace quadrics
