// Embree plugin vs kD-tree reference tracer on a reconstructed bunny: 512x512 primary rays and
// their shadow rays, and every Embree entry point (1, 4, 8, 16, 1M) bit-identical.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "../compare.hpp"
#include "io/triangle_mesh.hpp"
#include "mesh/sampler.hpp"
#include "reconstruct/reconstruct.hpp"

namespace {

quadrics::core::Model reconstructed_bunny() {
  const std::filesystem::path mesh_path = std::string(QUADRICS_DATA_DIR) + "/meshes/bunny00.off";
  if (!std::filesystem::exists(mesh_path))
    throw std::runtime_error("missing " + mesh_path.string() + ": run scenes/fetch-data.sh");
  quadrics::mesh::SampleOptions sampling;
  sampling.count = 200'000;
  sampling.seed = 7;
  quadrics::core::ReconstructOptions options;
  options.error = 0.002;
  return quadrics::reconstruction::reconstruct(
      quadrics::mesh::sample_mesh(quadrics::io::read_mesh(mesh_path), sampling), options);
}

TEST(BunnyEmbreeVsKdTree, PrimaryAndShadowRays512) {
  const quadrics::core::Model model = reconstructed_bunny();
  ASSERT_GT(model.cells().size(), 100u);
  // The finest leaves, and a coarser cut of the same tree.
  for (std::optional<double> level : {std::optional<double>(), std::optional<double>(0.01)}) {
    const plugin_test::Agreement a = plugin_test::compare_with_reference(model, level, 512);
    plugin_test::expect_agreement(a);
    std::printf(
        "level %s: %zu rays, %zu both hit, %zu hit/miss mismatches, %zu primID "
        "mismatches, %zu shadow mismatches of %zu\n",
        level ? std::to_string(*level).c_str() : "leaves", a.rays, a.both_hit, a.hit_mismatch,
        a.prim_mismatch, a.shadow_mismatch, a.shadow_rays);
  }
}

}  // namespace
