// The model inside instanced scenes and next to triangle meshes.
#include <gtest/gtest.h>

#include <cmath>

#include "embree_quadrics/embree_quadrics.hpp"
#include "quadric_core/intersect.hpp"
#include "test_support/analytic_models.hpp"
#include "trace_helpers.hpp"

namespace {

using plugin_test::Api;
using plugin_test::TestRay;

// Column-major 3x4 affine map (RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR): x' = L x + t.
struct Affine {
  float m[12];  // columns: L e0, L e1, L e2, t
  std::array<double, 3> apply(const std::array<double, 3>& x) const {
    return {m[0] * x[0] + m[3] * x[1] + m[6] * x[2] + m[9],
            m[1] * x[0] + m[4] * x[1] + m[7] * x[2] + m[10],
            m[2] * x[0] + m[5] * x[1] + m[8] * x[2] + m[11]};
  }
};

// Rotation by `angle` about z, uniform scale, translation.
Affine rotate_scale_translate(double angle, double scale, std::array<double, 3> t) {
  const float c = float(std::cos(angle) * scale), s = float(std::sin(angle) * scale);
  return {{c, s, 0, -s, c, 0, 0, 0, float(scale), float(t[0]), float(t[1]), float(t[2])}};
}

TEST(Instancing, TwoInstancesHitWithWorldNormals) {
  embree_quadrics::Device device("threads=1");
  // Sphere of radius 0.35 about (0.5,0.5,0.5) in the model's input frame (identity transform).
  const quadrics::core::Model model = quadrics::test::sphere_model(8);
  embree_quadrics::QuadricGeometry geometry(device.get(), model);
  embree_quadrics::Scene object(device.get());
  geometry.attach(object.get());
  object.commit();

  embree_quadrics::Scene world(device.get());
  const Affine xf[2] = {rotate_scale_translate(0.0, 1.0, {-2, 0, 0}),
                        rotate_scale_translate(0.7, 2.0, {3, 0, 0})};
  unsigned inst_id[2];
  for (int k = 0; k < 2; ++k) {
    RTCGeometry inst = rtcNewGeometry(device.get(), RTC_GEOMETRY_TYPE_INSTANCE);
    rtcSetGeometryInstancedScene(inst, object.get());
    rtcSetGeometryTransform(inst, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, xf[k].m);
    rtcCommitGeometry(inst);
    inst_id[k] = rtcAttachGeometry(world.get(), inst);
    rtcReleaseGeometry(inst);
  }
  world.commit();
  device.check();

  // Rays from above aimed at points on each world sphere, off-center.
  std::vector<TestRay> rays;
  std::vector<int> target;
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 8; ++j) {
      const double scale = k == 0 ? 1.0 : 2.0;
      const auto c = xf[k].apply({0.5, 0.5, 0.5});
      TestRay r;
      r.org = {float(c[0] + scale * 0.04 * (j - 4)), float(c[1] + scale * 0.03 * (j - 3)),
               float(c[2] + 10)};
      r.dir = {0.01f, -0.02f, -1};
      rays.push_back(r);
      target.push_back(k);
    }
  for (Api api : {Api::Single, Api::Packet4, Api::Packet8, Api::Packet16, Api::Stream}) {
    const auto hits = plugin_test::trace_embree(world.get(), rays, api);
    for (std::size_t i = 0; i < rays.size(); ++i) {
      const int k = target[i];
      ASSERT_TRUE(hits[i].hit()) << "ray " << i;
      EXPECT_EQ(hits[i].inst, inst_id[k]) << "ray " << i << " api " << int(api);
      EXPECT_EQ(hits[i].geom, 0u);
      // World hit point and world normal: Ng is in object space; the inverse transpose of a
      // rotation times uniform scale is the rotation (up to scale).
      const TestRay& r = rays[i];
      const std::array<double, 3> p{r.org[0] + hits[i].t * r.dir[0],
                                    r.org[1] + hits[i].t * r.dir[1],
                                    r.org[2] + hits[i].t * r.dir[2]};
      const auto c = xf[k].apply({0.5, 0.5, 0.5});
      const auto zero = xf[k].apply({0, 0, 0});
      const auto ng = xf[k].apply({hits[i].ng[0], hits[i].ng[1], hits[i].ng[2]});
      std::array<double, 3> n{ng[0] - zero[0], ng[1] - zero[1], ng[2] - zero[2]};
      std::array<double, 3> expected{p[0] - c[0], p[1] - c[1], p[2] - c[2]};
      const double radius = std::sqrt(expected[0] * expected[0] + expected[1] * expected[1] +
                                      expected[2] * expected[2]);
      EXPECT_NEAR(radius, 0.35 * (k == 0 ? 1.0 : 2.0), 1e-4) << "hit on the world sphere";
      const double nlen = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      for (int a = 0; a < 3; ++a)
        EXPECT_NEAR(n[a] / nlen, expected[a] / radius, 1e-4) << "ray " << i << " axis " << a;
    }
  }
}

// A square quad of two triangles at height z, spanning [lo, hi]^2 in x and y.
unsigned add_quad(RTCDevice device, RTCScene scene, float z, float lo, float hi) {
  RTCGeometry mesh = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(mesh, RTC_BUFFER_TYPE_VERTEX, 0,
                                                        RTC_FORMAT_FLOAT3, 3 * sizeof(float), 4));
  const float verts[12] = {lo, lo, z, hi, lo, z, hi, hi, z, lo, hi, z};
  std::copy(verts, verts + 12, v);
  auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
      mesh, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), 2));
  const unsigned tris[6] = {0, 1, 2, 0, 2, 3};
  std::copy(tris, tris + 6, idx);
  rtcCommitGeometry(mesh);
  const unsigned id = rtcAttachGeometry(scene, mesh);
  rtcReleaseGeometry(mesh);
  return id;
}

TEST(MixedScene, NearestSurfaceOfEitherKindWins) {
  embree_quadrics::Device device("threads=1");
  embree_quadrics::Scene scene(device.get());
  const unsigned ground = add_quad(device.get(), scene.get(), 0.5f, -5, 5);      // cuts the sphere
  const unsigned lid = add_quad(device.get(), scene.get(), 0.95f, 0.55f, 0.7f);  // above part of it
  embree_quadrics::QuadricGeometry geometry(device.get(), quadrics::test::sphere_model(8));
  const unsigned sphere = geometry.attach(scene.get());
  scene.commit();
  device.check();

  struct Case {
    float x, y;
    unsigned geom;
    double t;
  };
  const double top = 0.5 + std::sqrt(0.35 * 0.35 - 0.1 * 0.1);  // sphere at (0.4, 0.5)
  const std::vector<Case> cases = {
      {0.6f, 0.6f, lid, 10 - 0.95},      // the lid shadows the sphere top
      {0.4f, 0.5f, sphere, 10 - top},    // sphere above the ground
      {0.95f, 0.95f, ground, 10 - 0.5},  // outside the sphere: the ground
      {0.5f, 0.5f, sphere, 10 - 0.85},   // sphere pole
  };
  std::vector<TestRay> rays;
  for (const Case& c : cases) {
    TestRay r;
    r.org = {c.x, c.y, 10};
    r.dir = {0, 0, -1};
    rays.push_back(r);
  }
  for (Api api : {Api::Single, Api::Packet4, Api::Packet8, Api::Packet16, Api::Stream}) {
    const auto hits = plugin_test::trace_embree(scene.get(), rays, api);
    for (std::size_t i = 0; i < cases.size(); ++i) {
      EXPECT_EQ(hits[i].geom, cases[i].geom) << "case " << i << " api " << int(api);
      EXPECT_NEAR(hits[i].t, cases[i].t, 1e-5) << "case " << i;
    }
    // Occlusion sees either kind too.
    const auto occ =
        plugin_test::occluded_embree(scene.get(), rays, api == Api::Stream ? Api::Single : api);
    for (std::size_t i = 0; i < cases.size(); ++i) EXPECT_TRUE(occ[i]);
  }
  // Below the ground, looking up at the sphere's lower half through nothing else.
  TestRay up;
  up.org = {0.5f, 0.5f, -3};
  up.dir = {0, 0, 1};
  const auto h = plugin_test::trace_embree(scene.get(), {up}, Api::Single)[0];
  EXPECT_EQ(h.geom, sphere);
  EXPECT_NEAR(h.t, 3 + 0.15, 1e-5);
  EXPECT_LT(h.ng[2], -0.99f) << "outward normal at the bottom pole";
}

// What the geometry keeps of its own: one surface box per primitive (per non-empty cell of a
// clipped set; per region where the surface may lie, with the region's index, of a blended
// one), no more. The cells and padded boxes are the shared CellSet's (one LeafCell and one
// padded box per cell, and the blend's regions), which the geometry reads in place.
TEST(QuadricGeometryMemory, CountsThePerPrimitiveArrays) {
  embree_quadrics::Device device;
  const std::size_t per_cell = sizeof(quadrics::core::LeafCell) + sizeof(quadrics::Box3);
  {
    const auto cells = quadrics::core::CellSet::cut(quadrics::test::sphere_model(7), {}, false);
    const embree_quadrics::QuadricGeometry geometry(device.get(), cells);
    const std::size_t n = geometry.cells().size();
    ASSERT_GT(n, 50u);
    EXPECT_EQ(geometry.primitive_count(), n);
    EXPECT_EQ(geometry.memory_bytes(), n * sizeof(quadrics::Box3));
    EXPECT_GE(cells->memory_bytes(), n * per_cell);
    EXPECT_LT(cells->memory_bytes(), 2 * n * per_cell);
  }
  const auto cells = quadrics::core::CellSet::cut(quadrics::test::sphere_model(7));
  const embree_quadrics::QuadricGeometry geometry(device.get(), cells);
  const std::size_t n = geometry.cells().size(), p = geometry.primitive_count();
  const std::size_t regions = cells->blend()->regions().size();
  EXPECT_GT(p, n);  // the surface crosses several regions of most cells
  EXPECT_LE(p, regions);
  EXPECT_EQ(geometry.memory_bytes(), p * (sizeof(quadrics::Box3) + sizeof(std::uint32_t)));
  EXPECT_GE(cells->memory_bytes(), n * per_cell + regions * sizeof(quadrics::core::Blend::Region));
}

// The geometry shares the application's cells: no copy, the same array.
TEST(QuadricGeometryMemory, SharesTheApplicationsCells) {
  embree_quadrics::Device device;
  const auto cells = quadrics::core::CellSet::cut(quadrics::test::sphere_model(5));
  embree_quadrics::QuadricGeometry geometry(device.get(), cells);
  EXPECT_EQ(geometry.cells().data(), cells->cells().data());
  EXPECT_EQ(geometry.cell_set().get(), cells.get());
  EXPECT_EQ(cells.use_count(), 2);
}

}  // namespace
