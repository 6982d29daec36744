// The render frame (renderer/render_frame.hpp): one model scaled from 1e-20 to 1e20 renders the
// same image with both tracers (issue 15: at 1e-20 and 1e-10 the default camera stood too far
// back to see it, 0 and 28 of 905 pixels; from about 2e18 Embree dropped the model's bounds and
// refused the rays, a blank image with exit 0).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <numeric>
#include <string>

#include "quadric_core/model.hpp"
#include "renderer/compare.hpp"
#include "renderer/embree_tracer.hpp"
#include "renderer/kdtree_scene_tracer.hpp"
#include "renderer/render.hpp"
#include "test_support/analytic_models.hpp"

namespace quadrics::renderer {
namespace {

namespace fs = std::filesystem;

constexpr int kWidth = 64, kHeight = 48;

// The 64-cell sphere model (radius 0.35 in the unit cube, blended) with every input coordinate
// multiplied by `scale` (its transform scaled, off-centre), rendered as `quadrics render
// FILE --ground --ao 4` would: the default camera framing the bounds, the default lights with
// shadows, ambient occlusion, a ground plane (unless `ground` is false).
Framebuffer render_at(double scale, const std::string& tracer, bool ground = true) {
  // One directory per test: ctest runs the tests of this file in parallel processes.
  const fs::path dir =
      fs::temp_directory_path() / (std::string("quadrics_test_render_frame_") +
                                   ::testing::UnitTest::GetInstance()->current_test_info()->name());
  fs::create_directories(dir);
  const fs::path file = dir / "sphere.qsm";
  core::save_model(
      file, test::sphere_model(6, core::ModelTransform(2 * scale, Vec3(0.3, -0.2, 0.1) * scale)));
  SceneDesc scene = scene_for_input(file);
  scene.image.width = kWidth, scene.image.height = kHeight, scene.image.spp = 2;
  scene.ao.samples = 4;
  WorldOptions wo;
  wo.ground = ground;
  World world;
  try {
    world = load_world(scene, wo);
  } catch (...) {
    fs::remove_all(dir);
    throw;
  }
  fs::remove_all(dir);
  const Camera camera(frame_bounds(scene.camera, world.bounds, double(kWidth) / kHeight), kWidth,
                      kHeight);
  const Lighting lighting = make_lighting(scene, camera, world.bounds);
  RenderOptions o;
  o.width = kWidth, o.height = kHeight, o.spp = scene.image.spp;
  o.progress = false;
  RenderStats stats;
  if (tracer == "kdtree")
    return render(world, KdTreeSceneTracer(world), camera, lighting, o, stats);
  return render(world, EmbreeTracer(world, 16, 0), camera, lighting, o, stats);
}

ImageFile as_file(const Framebuffer& fb) {
  ImageFile f;
  f.fb = fb;
  f.has_alpha = f.has_normal = f.has_aovs = true;
  return f;
}

std::size_t covered(const Framebuffer& fb) {
  return std::size_t(
      std::count_if(fb.alpha.begin(), fb.alpha.end(), [](float a) { return a > 0; }));
}

// Against the Embree image at scale 1: the same coverage pixel for pixel, the same colours to
// float rounding (PSNR >= 60 dB, as between the two tracers at one scale: a scale that is not a
// power of two rounds the rays differently by an ulp or so), and the depth channel in world
// units, so `scale` times the reference's.
TEST(RenderFrame, OneModelFrom1e_30To1e30GivesOneImageWithBothTracers) {
  const Framebuffer reference = render_at(1, "embree");
  // The sphere and its ground fill much of the view (not a blank image to begin with).
  ASSERT_GT(covered(reference), reference.pixels() / 4);
  std::size_t centre = 0;
  for (std::size_t i = 0; i < reference.pixels(); ++i)
    if (reference.alpha[i] == 1 && reference.cell[i] >= 0) centre = i;
  ASSERT_GT(centre, 0u);  // a pixel wholly on the model
  for (const double scale : {1e-30, 1e-20, 1e-10, 1.0, 1e10, 1e20, 1e30})
    for (const char* tracer : {"embree", "kdtree"}) {
      char what[64];
      std::snprintf(what, sizeof what, "%s at scale %g", tracer, scale);
      SCOPED_TRACE(what);
      const Framebuffer fb = render_at(scale, tracer);
      const CompareResult r = compare_images(as_file(fb), as_file(reference));
      EXPECT_EQ(r.covered_a, r.covered_b);
      EXPECT_EQ(r.holes, 0u);
      EXPECT_EQ(r.extras, 0u);
      EXPECT_GT(r.psnr, 60);
      EXPECT_LT(r.max_normal_angle, 0.01);
      EXPECT_EQ(fb.cell, reference.cell);
      EXPECT_NEAR(fb.depth[centre] / scale, reference.depth[centre],
                  1e-5 * reference.depth[centre]);
    }
}

// Quadrics alone hold any scale a double does: at 1e-300 and 1e300 the same image (the EXR's
// float depth channel saturates beyond 3.4e38, so only the colour, coverage and cells are
// compared there).
TEST(RenderFrame, QuadricsBeyondFloatRangeGiveTheSameImage) {
  const Framebuffer reference = render_at(1, "embree", false);
  ASSERT_GT(covered(reference), reference.pixels() / 20);  // the sphere, not a blank image
  for (const double scale : {1e-300, 1e-100, 1e100, 1e300})
    for (const char* tracer : {"embree", "kdtree"}) {
      char what[64];
      std::snprintf(what, sizeof what, "%s at scale %g", tracer, scale);
      SCOPED_TRACE(what);
      const Framebuffer fb = render_at(scale, tracer, false);
      const CompareResult r = compare_images(as_file(fb), as_file(reference));
      EXPECT_EQ(r.holes, 0u);
      EXPECT_EQ(r.extras, 0u);
      EXPECT_GT(r.psnr, 60);
      EXPECT_EQ(fb.cell, reference.cell);
    }
}

// Beyond float's range a ground (a float square of 50 diagonals) cannot be built: refused, naming
// it, rather than drawn as an infinite or collapsed square.
TEST(RenderFrame, AGroundBeyondFloatRangeIsRefused) {
  for (const double scale : {1e-100, 1e100}) {
    try {
      render_at(scale, "embree");
      ADD_FAILURE() << "rendered at " << scale;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("sphere.qsm: --ground: a plane of side "),
                std::string::npos)
          << e.what();
      EXPECT_NE(std::string(e.what()).find("is beyond float range"), std::string::npos) << e.what();
    }
  }
}

// Similarity::normalizing: a power-of-two scale bringing the diagonal into [1/2, 1), centred,
// exact both ways; the identity for an empty box.
TEST(RenderFrame, NormalizingCentresAndScalesByAPowerOfTwo) {
  for (const double scale : {1e-300, 1e-20, 1.0, 3e7, 1e20, 1e300}) {
    const Box3 b(Vec3(1, 2, 3) * scale, Vec3(4, 2.5, 7) * scale);
    const Similarity s = Similarity::normalizing(b);
    int exponent = 0;
    EXPECT_EQ(std::frexp(s.scale(), &exponent), 0.5) << scale;  // a power of two
    const double diagonal = (s.point(b.hi) - s.point(b.lo)).norm();
    EXPECT_GE(diagonal, 0.5) << scale;
    EXPECT_LT(diagonal, 1) << scale;
    EXPECT_LT((s.point(b.lo) + s.point(b.hi)).norm(), 1e-15) << scale;
    EXPECT_EQ(s.inverse().point(s.point(b.hi)), b.hi) << scale;
  }
  const Similarity none = Similarity::normalizing(Box3());
  EXPECT_EQ(none.scale(), 1);
  EXPECT_EQ(none.offset(), Vec3::Zero());
}

}  // namespace
}  // namespace quadrics::renderer
