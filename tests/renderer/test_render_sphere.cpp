// Renders of a one-cell model whose quadric is the unit sphere: exact answers are known.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <numeric>

#include "renderer/compare.hpp"
#include "renderer/embree_tracer.hpp"
#include "renderer/kdtree_scene_tracer.hpp"
#include "renderer/render.hpp"
#include "test_support/analytic_models.hpp"
#include "util/error.hpp"

namespace quadrics {
namespace {

// The sphere placed by `placements` (instanced when not the identity), optionally on a plane,
// traced in the render frame load_world would choose.
renderer::World sphere_world(
    std::vector<renderer::Affine> placements = {renderer::Affine::Identity()}, bool plane = false) {
  renderer::World w;
  w.name = "test";
  renderer::Prototype p;
  p.type = renderer::ShapeType::Quadrics;
  p.path = "sphere";
  p.model =
      std::make_shared<const core::Model>(test::unit_sphere_model());  // one cell, [-1.25, 1.25]^3
  p.cells = core::CellSet::cut(*p.model);
  p.bounds = Box3(Vec3::Constant(-1.25), Vec3::Constant(1.25));
  w.prototypes.push_back(p);
  for (const renderer::Affine& a : placements) {
    renderer::Surface s;
    s.to_world = a;
    s.normal_to_world = a.linear().inverse().transpose();
    s.instanced = !a.matrix().isIdentity(0);
    s.path = "sphere";
    w.surfaces.push_back(s);
    for (int i = 0; i < 8; ++i) w.bounds.extend(a * p.bounds.corner(i));
  }
  w.render_from_world = renderer::Similarity::normalizing(w.bounds);  // as load_world chooses it
  if (plane) {
    renderer::Prototype g;
    g.type = renderer::ShapeType::Plane;
    g.path = "plane";
    const float h = 10;
    g.mesh.vertices = {{-h, -1, -h}, {h, -1, -h}, {h, -1, h}, {-h, -1, h}};
    g.mesh.triangles = {{0, 2, 1}, {0, 3, 2}};
    g.baked = true;
    w.prototypes.push_back(g);
    renderer::Surface s;
    s.prototype = 1;
    s.path = "plane";
    w.surfaces.push_back(s);
  }
  return w;
}

constexpr int kSize = 256;
constexpr double kDistance = 4, kFov = 40;

renderer::Camera test_camera() {
  renderer::CameraDesc d;
  d.eye = Vec3(0, 0, kDistance);
  d.look_at = Vec3(0, 0, 0);
  d.fov = kFov;
  return renderer::Camera(d, kSize, kSize);
}

renderer::Framebuffer draw(const renderer::World& w, const renderer::Tracer& t, int spp,
                           int threads = 0, renderer::Aov aov = renderer::Aov::Color) {
  const renderer::Camera cam = test_camera();
  renderer::SceneDesc scene;
  const renderer::Lighting lighting = make_lighting(scene, cam, w.bounds);
  renderer::RenderOptions o;
  o.width = o.height = kSize;
  o.spp = spp;
  o.threads = threads;
  o.progress = false;
  o.aov = aov;
  renderer::RenderStats stats;
  return renderer::render(w, t, cam, lighting, o, stats);
}

// Projected area of the unit sphere seen from kDistance, in pixels: its silhouette is a
// circle of half-angle asin(1/D), of radius tan(asin(1/D)) = 1/sqrt(D^2-1) on the image plane.
double analytic_disc_pixels() {
  const double r = 1 / std::sqrt(kDistance * kDistance - 1);
  const double pixels_per_unit = (kSize / 2.0) / std::tan(kFov / 2 * M_PI / 180);
  return M_PI * r * r * pixels_per_unit * pixels_per_unit;
}

double coverage(const renderer::Framebuffer& fb) {
  return std::accumulate(fb.alpha.begin(), fb.alpha.end(), 0.0);
}

renderer::ImageFile as_file(const renderer::Framebuffer& fb) {
  renderer::ImageFile f;
  f.fb = fb;
  f.has_alpha = f.has_normal = f.has_aovs = true;
  return f;
}

TEST(RenderSphere, EmbreeCoverageMatchesTheAnalyticDisc) {
  const renderer::World w = sphere_world();
  const renderer::EmbreeTracer tracer(w, 16, 0);
  const double expected = analytic_disc_pixels();
  const double got = coverage(draw(w, tracer, 16));
  EXPECT_LT(std::abs(got - expected) / expected, 0.005)
      << "coverage " << got << " px, disc " << expected << " px";
}

TEST(RenderSphere, KdTreeCoverageMatchesTheAnalyticDisc) {
  const renderer::World w = sphere_world();
  const renderer::KdTreeSceneTracer tracer(w);
  const double expected = analytic_disc_pixels();
  const double got = coverage(draw(w, tracer, 16));
  EXPECT_LT(std::abs(got - expected) / expected, 0.005)
      << "coverage " << got << " px, disc " << expected << " px";
}

TEST(RenderSphere, KdTreeAndEmbreeTracersGiveTheSameImage) {
  const renderer::World w =
      sphere_world({renderer::Affine::Identity()}, true);  // with a ground plane and shadows
  const renderer::EmbreeTracer embree(w, 16, 0);
  const renderer::KdTreeSceneTracer kdtree(w);
  const renderer::Framebuffer a = draw(w, kdtree, 4), b = draw(w, embree, 4);
  const renderer::CompareResult r = renderer::compare_images(as_file(a), as_file(b));
  EXPECT_EQ(r.holes, 0u);
  EXPECT_EQ(r.extras, 0u);
  EXPECT_EQ(a.alpha, b.alpha);
  EXPECT_EQ(a.cell, b.cell);
  EXPECT_LT(r.max_normal_angle, 0.01);
  EXPECT_GT(r.psnr, 60);
}

TEST(RenderSphere, PacketWidthsAndThreadCountsGiveIdenticalImages) {
  const renderer::World w = sphere_world({renderer::Affine::Identity()}, true);
  const renderer::EmbreeTracer t16(w, 16, 0);
  const renderer::Framebuffer reference = draw(w, t16, 4, 2);
  for (int width : {1, 4, 8}) {
    const renderer::EmbreeTracer t(w, width, 0);
    const renderer::Framebuffer fb = draw(w, t, 4, 2);
    EXPECT_EQ(fb.rgb, reference.rgb) << "packet " << width;
    EXPECT_EQ(fb.depth, reference.depth) << "packet " << width;
  }
  const renderer::Framebuffer one_thread = draw(w, t16, 4, 1);
  EXPECT_EQ(one_thread.rgb, reference.rgb);
  EXPECT_EQ(one_thread.normal, reference.normal);
}

TEST(RenderSphere, AovsAtTheCenterPixel) {
  const renderer::World w = sphere_world();
  const renderer::EmbreeTracer t(w, 16, 0);
  const renderer::Framebuffer fb = draw(w, t, 1, 0, renderer::Aov::Cells);
  const std::size_t c = std::size_t(kSize / 2) * kSize + kSize / 2;
  EXPECT_EQ(fb.alpha[c], 1.f);
  EXPECT_EQ(fb.cell[c], 0.f);
  EXPECT_EQ(fb.kind[c], float(core::CellKind::General));
  EXPECT_NEAR(fb.depth[c], kDistance - 1, 1e-3);  // the pixel center is ~0.003 px off axis
  EXPECT_NEAR(fb.normal[3 * c + 2], 1, 1e-4);
  EXPECT_EQ(fb.alpha[0], 0.f);
  EXPECT_EQ(fb.cell[0], -1.f);
  EXPECT_TRUE(std::isinf(fb.depth[0]));
}

TEST(RenderSphere, InstancesLandWhereTheirTransformsPutThem) {
  // Two half-size spheres, left and right: their coverage is twice a quarter-size disc (at
  // those distances) and the world normal at each center faces the camera.
  renderer::Affine left = renderer::Affine::Identity(), right = renderer::Affine::Identity();
  left.translate(Vec3(-1, 0, 0)).scale(0.5);
  right.translate(Vec3(1, 0, 0)).scale(0.5);
  const renderer::World w = sphere_world({left, right});
  const renderer::EmbreeTracer embree(w, 8, 0);
  const renderer::KdTreeSceneTracer kdtree(w);
  const renderer::Framebuffer a = draw(w, embree, 1), b = draw(w, kdtree, 1);
  EXPECT_EQ(a.alpha, b.alpha);
  const std::size_t center = std::size_t(kSize / 2) * kSize + kSize / 2;
  EXPECT_EQ(a.alpha[center], 0.f);  // between the two
  // Pixel column of x = +1 at depth 0: kSize/2 * (1 + (1/D) / tan(fov/2)).
  const int px = int(kSize / 2 * (1 + (1 / kDistance) / std::tan(kFov / 2 * M_PI / 180)));
  const std::size_t i = std::size_t(kSize / 2) * kSize + std::size_t(px);
  EXPECT_EQ(a.alpha[i], 1.f);
  EXPECT_GT(a.normal[3 * i + 2], 0.95f);
  EXPECT_EQ(b.cell[i], 0.f);
}

TEST(RenderSphere, MixedTopLevelAndInstancedQuadricsWithShadows) {
  // A top-level model beside an instanced one, shadows on a plane, 16-wide packets: once hung
  // inside Embree's coherent rtcOccluded16; must finish and agree with the reference tracer.
  renderer::Affine small = renderer::Affine::Identity();
  small.translate(Vec3(1.4, -0.5, 0.5)).scale(0.5);
  const renderer::World w = sphere_world({renderer::Affine::Identity(), small}, true);
  const renderer::EmbreeTracer embree(w, 16, 0);
  const renderer::KdTreeSceneTracer kdtree(w);
  const renderer::Framebuffer a = draw(w, embree, 1), b = draw(w, kdtree, 1);
  EXPECT_EQ(a.alpha, b.alpha);
  const renderer::CompareResult r = renderer::compare_images(as_file(a), as_file(b));
  EXPECT_GT(r.psnr, 60);
}

// Every channel of two framebuffers, bit for bit (progressive frames against render()).
void expect_same_channels(const renderer::Framebuffer& a, const renderer::Framebuffer& b) {
  EXPECT_EQ(a.rgb, b.rgb);
  EXPECT_EQ(a.alpha, b.alpha);
  EXPECT_EQ(a.normal, b.normal);
  EXPECT_EQ(a.depth, b.depth);
  EXPECT_EQ(a.cell, b.cell);
  EXPECT_EQ(a.kind, b.kind);
}

// Options of the progressive tests: 2 threads, no progress bar.
renderer::RenderOptions frame_options(int width, int height, int spp) {
  renderer::RenderOptions o;
  o.width = width, o.height = height;
  o.spp = spp;
  o.threads = 2;
  o.progress = false;
  return o;
}

// Progressive rendering (render_samples): samples 0, 1 and 2-3 of a 4-sample frame, traced in
// three calls, resolve to render()'s 4-sample image bit for bit, in every channel, with shadows
// (the plane), ambient occlusion (each sample's stream goes on into its AO rays) and each AOV.
TEST(RenderSphere, AccumulatingOnePlusOnePlusTwoSamplesEqualsAFourSampleRender) {
  const renderer::World w = sphere_world({renderer::Affine::Identity()}, true);
  const renderer::EmbreeTracer tracer(w, 16, 0);
  const renderer::Camera cam = test_camera();
  renderer::SceneDesc scene;
  scene.ao.samples = 2;
  const renderer::Lighting lighting = make_lighting(scene, cam, w.bounds);
  for (const renderer::Aov aov :
       {renderer::Aov::Color, renderer::Aov::Depth, renderer::Aov::Cells}) {
    renderer::RenderOptions o = frame_options(100, 75, 4);  // not whole tiles
    o.aov = aov;
    o.seed = 3;
    renderer::RenderStats once, parts;
    const renderer::Framebuffer reference = renderer::render(w, tracer, cam, lighting, o, once);
    renderer::Accumulation acc(o);
    EXPECT_EQ(renderer::render_samples(w, tracer, cam, lighting, 1, acc, parts), 1);
    const renderer::Framebuffer first = acc.resolve();
    EXPECT_EQ(renderer::render_samples(w, tracer, cam, lighting, 1, acc, parts), 1);
    EXPECT_FALSE(acc.complete());
    EXPECT_EQ(renderer::render_samples(w, tracer, cam, lighting, 5, acc, parts), 2);  // clamped
    EXPECT_TRUE(acc.complete());
    EXPECT_EQ(renderer::render_samples(w, tracer, cam, lighting, 1, acc, parts), 0);
    expect_same_channels(acc.resolve(), reference);
    EXPECT_EQ(parts.rays(), once.rays());
    EXPECT_NE(first.rgb, reference.rgb);  // one sample is not four
  }
}

// A pass traced in parts (render_pass_part: the viewer's first full-size sample), then finished
// by render_samples, and a last pass in one part: render()'s image bit for bit, with the same
// rays. Until a part reaches the last tile the frame's sample count does not grow.
TEST(RenderSphere, APassTracedInPartsEqualsTheSameSampleInOne) {
  const renderer::World w = sphere_world({renderer::Affine::Identity()}, true);
  const renderer::EmbreeTracer tracer(w, 16, 0);
  const renderer::Camera cam = test_camera();
  renderer::SceneDesc scene;
  scene.ao.samples = 2;  // each sample's stream goes on into its AO rays
  const renderer::Lighting lighting = make_lighting(scene, cam, w.bounds);
  // 7 x 5 tiles, not whole ones at the right and bottom.
  renderer::RenderOptions o = frame_options(100, 75, 4);
  o.seed = 5;
  renderer::RenderStats once, parts;
  const renderer::Framebuffer reference = renderer::render(w, tracer, cam, lighting, o, once);
  renderer::Accumulation acc(o);
  ASSERT_EQ(acc.tiles(), 35);
  EXPECT_EQ(renderer::render_pass_part(w, tracer, cam, lighting, 10, acc, parts), 10);
  EXPECT_EQ(acc.samples(), 0);
  EXPECT_EQ(acc.pass_tiles(), 10);
  EXPECT_EQ(renderer::render_pass_part(w, tracer, cam, lighting, 12, acc, parts), 12);
  EXPECT_EQ(acc.pass_tiles(), 22);
  EXPECT_EQ(renderer::render_samples(w, tracer, cam, lighting, 3, acc, parts), 3);
  EXPECT_EQ(acc.samples(), 3);
  EXPECT_EQ(acc.pass_tiles(), 0);
  EXPECT_EQ(renderer::render_pass_part(w, tracer, cam, lighting, 100, acc, parts), 35);
  EXPECT_TRUE(acc.complete());
  EXPECT_EQ(renderer::render_pass_part(w, tracer, cam, lighting, 1, acc, parts), 0);
  expect_same_channels(acc.resolve(), reference);
  EXPECT_EQ(parts.rays(), once.rays());
}

// A restarted accumulation (the viewer's next frame: the same memory) and a framebuffer resolved
// into again give a fresh render's image in every channel: pixels the old view hit and the new
// one misses get the empty pixel's depth, cell and normal back.
TEST(RenderSphere, ARestartedAccumulationResolvedIntoAnOldFramebufferIsAFreshRender) {
  const renderer::World w = sphere_world({renderer::Affine::Identity()}, true);
  const renderer::EmbreeTracer tracer(w, 16, 0);
  const renderer::Camera near = test_camera();
  renderer::CameraDesc far_desc;
  far_desc.eye = Vec3(1.5, 0.5, 3 * kDistance);  // the sphere small and off center
  far_desc.look_at = Vec3(0, 0, 0);
  far_desc.fov = kFov;
  const renderer::Camera far(far_desc, kSize, kSize);
  const renderer::SceneDesc scene;
  renderer::RenderOptions o = frame_options(kSize, kSize, 2);
  o.aov = renderer::Aov::Cells;
  renderer::RenderStats stats;
  renderer::Accumulation acc(o);
  const renderer::Lighting near_light = make_lighting(scene, near, w.bounds);
  renderer::render_samples(w, tracer, near, near_light, 2, acc, stats);
  renderer::Framebuffer fb;
  acc.resolve(fb);
  const renderer::Lighting far_light = make_lighting(scene, far, w.bounds);
  renderer::RenderOptions smaller = o;  // a moving view's frame in between
  smaller.width = smaller.height = kSize / 3;
  acc.restart(smaller);
  renderer::render_samples(w, tracer, near, near_light, 1, acc, stats);
  EXPECT_EQ(acc.resolve().width, kSize / 3);
  acc.restart(o);
  EXPECT_EQ(acc.samples(), 0);
  renderer::render_samples(w, tracer, far, far_light, 2, acc, stats);
  acc.resolve(fb);
  const renderer::Framebuffer reference = renderer::render(w, tracer, far, far_light, o, stats);
  EXPECT_LT(std::count(reference.alpha.begin(), reference.alpha.end(), 0.f),
            std::ptrdiff_t(reference.pixels()));
  expect_same_channels(fb, reference);
}

// The thread count does not change an accumulated image either.
TEST(RenderSphere, AccumulationIsTheSameForAnyThreadCount) {
  const renderer::World w = sphere_world({renderer::Affine::Identity()}, true);
  const renderer::EmbreeTracer tracer(w, 16, 0);
  const renderer::Camera cam = test_camera();
  const renderer::Lighting lighting = make_lighting(renderer::SceneDesc{}, cam, w.bounds);
  std::vector<float> rgb[2];
  for (int threads : {1, 2}) {
    renderer::RenderOptions o;
    o.width = o.height = 64;
    o.spp = 3;
    o.threads = threads;
    renderer::Accumulation acc(o);
    renderer::RenderStats stats;
    renderer::render_samples(w, tracer, cam, lighting, 2, acc, stats);
    renderer::render_samples(w, tracer, cam, lighting, 1, acc, stats);
    rgb[threads - 1] = acc.resolve().rgb;
  }
  EXPECT_EQ(rgb[0], rgb[1]);
}

TEST(RenderSphere, AccumulationRefusesEmptyFrames) {
  renderer::RenderOptions o;
  o.spp = 0;
  EXPECT_THROW(renderer::Accumulation{o}, quadrics::Error);
  o.spp = 1;
  o.width = 0;
  EXPECT_THROW(renderer::Accumulation{o}, quadrics::Error);
}

TEST(RenderSphere, KdTreeRejectsMeshes) {
  renderer::World w = sphere_world();
  renderer::Prototype m;
  m.type = renderer::ShapeType::Mesh;
  m.mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.mesh.triangles = {{0, 1, 2}};
  w.prototypes.push_back(m);
  renderer::Surface s;
  s.prototype = 1;
  s.path = "objects[1]";
  w.surfaces.push_back(s);
  try {
    renderer::KdTreeSceneTracer t(w);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()),
              "test: objects[1]: --tracer kdtree traces only quadrics and plane objects, not mesh "
              "(use --tracer embree)");
  }
}

}  // namespace
}  // namespace quadrics
