// Filter functions see every candidate hit and can reject it; ray masks; device errors.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "embree_quadrics/embree_quadrics.hpp"
#include "test_support/analytic_models.hpp"
#include "trace_helpers.hpp"

namespace {

using plugin_test::Api;
using plugin_test::TestRay;

struct SphereScene {
  embree_quadrics::Device device{"threads=1"};
  quadrics::core::Model model;
  embree_quadrics::QuadricGeometry geometry;
  embree_quadrics::Scene scene{device.get()};
  unsigned geom_id;
  explicit SphereScene(int depth)
      : model(quadrics::test::sphere_model(depth)), geometry(device.get(), model) {
    geom_id = geometry.attach(scene.get());
    scene.commit();
    device.check();
  }
};

// A ray straight down the z axis through the sphere (center 0.5, radius 0.35), slightly off
// the cell faces at x = y = 0.5.
TestRay down_the_axis() {
  TestRay r;
  r.org = {0.5123f, 0.4871f, 3.0f};
  r.dir = {0, 0, -1};
  return r;
}

double front_t(const TestRay& r) {
  const double dx = r.org[0] - 0.5, dy = r.org[1] - 0.5;
  return r.org[2] - 0.5 - std::sqrt(0.35 * 0.35 - dx * dx - dy * dy);
}
double back_t(const TestRay& r) {
  const double dx = r.org[0] - 0.5, dy = r.org[1] - 0.5;
  return r.org[2] - 0.5 + std::sqrt(0.35 * 0.35 - dx * dx - dy * dy);
}

// The filter's data travels in an extended intersection context (Embree's documented way).
struct RejectingContext {
  RTCIntersectContext context;
  unsigned rejected_prim = RTC_INVALID_GEOMETRY_ID;
  bool reject_front_faces = false;
  int calls = 0;
};

void reject_filter(const RTCFilterFunctionNArguments* args) {
  auto* ctx = reinterpret_cast<RejectingContext*>(args->context);
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] == 0) continue;
    ++ctx->calls;
    const bool facing =
        RTCHitN_Ng_z(args->hit, args->N, i) * RTCRayN_dir_z(args->ray, args->N, i) < 0;
    if (RTCHitN_primID(args->hit, args->N, i) == ctx->rejected_prim ||
        (ctx->reject_front_faces && facing))
      args->valid[i] = 0;
  }
}

bool native_packets16(RTCScene scene) {
  RTCDevice device = rtcGetSceneDevice(scene);  // a new reference
  const bool native = rtcGetDeviceProperty(device, RTC_DEVICE_PROPERTY_NATIVE_RAY16_SUPPORTED) != 0;
  rtcReleaseDevice(device);
  return native;
}

// Traces `r` in every lane of a W-wide packet but lane 1 (inactive, must stay untouched) with
// the given context; returns the last lane's result.
template <int W, typename RayHitW, typename Fn>
RTCRayHit trace_in_packet(RTCScene scene, RTCIntersectContext* ctx, const TestRay& r, Fn fn) {
  alignas(64) RayHitW p{};
  alignas(64) int valid[W];
  for (int i = 0; i < W; ++i) {
    valid[i] = i != 1 ? -1 : 0;
    p.ray.org_x[i] = r.org[0], p.ray.org_y[i] = r.org[1], p.ray.org_z[i] = r.org[2];
    p.ray.dir_x[i] = r.dir[0], p.ray.dir_y[i] = r.dir[1], p.ray.dir_z[i] = r.dir[2];
    p.ray.tnear[i] = r.tnear, p.ray.tfar[i] = r.tfar, p.ray.mask[i] = r.mask;
    p.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
  }
  fn(valid, scene, ctx, &p);
  // Without native 16-wide packets (AVX2), Embree 3.13 traces rtcIntersect16 as two 8-wide
  // packets and hands the callbacks the inactive lane as valid (seen: N = 8, valid all -1); with
  // a rejecting filter that lane comes back holding the rejected hit. Its emulation, not ours.
  if (W < 16 || native_packets16(scene)) {
    EXPECT_EQ(p.hit.geomID[1], RTC_INVALID_GEOMETRY_ID) << "inactive lane untouched";
    EXPECT_EQ(p.ray.tfar[1], r.tfar) << "inactive lane untouched";
  }
  RTCRayHit out = plugin_test::to_rayhit(r);
  out.ray.tfar = p.ray.tfar[W - 1];
  out.hit.geomID = p.hit.geomID[W - 1];
  out.hit.primID = p.hit.primID[W - 1];
  return out;
}

RTCRayHit trace_with(Api api, RTCScene scene, RTCIntersectContext* ctx, const TestRay& r) {
  switch (api) {
    case Api::Packet4:
      return trace_in_packet<4, RTCRayHit4>(
          scene, ctx, r, [](int* v, RTCScene s, RTCIntersectContext* c, RTCRayHit4* p) {
            rtcIntersect4(v, s, c, p);
          });
    case Api::Packet8:
      return trace_in_packet<8, RTCRayHit8>(
          scene, ctx, r, [](int* v, RTCScene s, RTCIntersectContext* c, RTCRayHit8* p) {
            rtcIntersect8(v, s, c, p);
          });
    case Api::Packet16:
      return trace_in_packet<16, RTCRayHit16>(
          scene, ctx, r, [](int* v, RTCScene s, RTCIntersectContext* c, RTCRayHit16* p) {
            rtcIntersect16(v, s, c, p);
          });
    default: {
      RTCRayHit rh = plugin_test::to_rayhit(r);
      rtcIntersect1(scene, ctx, &rh);
      return rh;
    }
  }
}

TEST(Filter, RejectingOneCellReportsTheNextSurface) {
  SphereScene s(9);
  const TestRay r = down_the_axis();
  const auto first = plugin_test::trace_embree(s.scene.get(), {r}, Api::Single)[0];
  ASSERT_TRUE(first.hit());
  EXPECT_NEAR(first.t, front_t(r), 1e-6);

  for (Api api : {Api::Single, Api::Packet4, Api::Packet8, Api::Packet16}) {
    RejectingContext ctx;
    rtcInitIntersectContext(&ctx.context);
    ctx.context.filter = reject_filter;
    ctx.rejected_prim = first.prim;
    const RTCRayHit rh = trace_with(api, s.scene.get(), &ctx.context, r);
    ASSERT_EQ(rh.hit.geomID, s.geom_id) << "api " << int(api);
    EXPECT_NE(rh.hit.primID, first.prim);
    EXPECT_NEAR(rh.ray.tfar, back_t(r), 1e-6) << "the far side of the sphere";
    EXPECT_GE(ctx.calls, 2);
  }
}

TEST(Filter, RejectedRootFallsBackToTheOtherRootOfTheSameCell) {
  SphereScene s(0);  // one cell: the whole cube, both roots inside it
  ASSERT_EQ(s.geometry.cells().size(), 1u);
  const TestRay r = down_the_axis();
  RejectingContext ctx;
  rtcInitIntersectContext(&ctx.context);
  ctx.context.filter = reject_filter;
  ctx.reject_front_faces = true;
  RTCRayHit rh = plugin_test::to_rayhit(r);
  rtcIntersect1(s.scene.get(), &ctx.context, &rh);
  ASSERT_EQ(rh.hit.geomID, s.geom_id);
  EXPECT_EQ(rh.hit.primID, 0u);
  EXPECT_NEAR(rh.ray.tfar, back_t(r), 1e-6);
  EXPECT_LT(rh.hit.Ng_z, -0.99f) << "Ng is the outward gradient (down at the bottom), not flipped";
  EXPECT_EQ(ctx.calls, 2);
}

void reject_all(const RTCFilterFunctionNArguments* args) {
  for (unsigned i = 0; i < args->N; ++i) args->valid[i] = 0;
}

TEST(Filter, GeometryOcclusionFilterCanMakeTheModelTransparent) {
  SphereScene s(8);
  const TestRay r = down_the_axis();
  EXPECT_TRUE(plugin_test::occluded_embree(s.scene.get(), {r}, Api::Single)[0]);
  rtcSetGeometryOccludedFilterFunction(s.geometry.get(), reject_all);
  rtcSetGeometryIntersectFilterFunction(s.geometry.get(), reject_all);
  rtcCommitGeometry(s.geometry.get());
  s.scene.commit();
  s.device.check();
  for (Api api : {Api::Single, Api::Packet4, Api::Packet8, Api::Packet16}) {
    EXPECT_FALSE(plugin_test::occluded_embree(s.scene.get(), {r, r, r}, api)[2]);
    EXPECT_FALSE(plugin_test::trace_embree(s.scene.get(), {r, r, r}, api)[2].hit());
  }
}

TEST(Masks, CallbacksHonorTheGeometryMask) {
  SphereScene s(8);
  s.geometry.set_mask(0b10);
  s.scene.commit();
  TestRay r = down_the_axis();
  r.mask = 0b01;
  TestRay seen = r;
  seen.mask = 0b11;
  for (Api api : {Api::Single, Api::Packet4, Api::Packet8, Api::Packet16, Api::Stream}) {
    const auto hits = plugin_test::trace_embree(s.scene.get(), {r, seen}, api);
    EXPECT_FALSE(hits[0].hit()) << "api " << int(api);
    EXPECT_TRUE(hits[1].hit()) << "api " << int(api);
  }
  for (Api api : {Api::Single, Api::Packet4, Api::Packet8, Api::Packet16}) {
    const auto occ = plugin_test::occluded_embree(s.scene.get(), {r, seen}, api);
    EXPECT_FALSE(occ[0]);
    EXPECT_TRUE(occ[1]);
  }
}

TEST(Rays, TnearAndTfarBoundTheHits) {
  SphereScene s(8);
  TestRay r = down_the_axis();
  r.tnear = float(front_t(r) + 0.01);  // starts inside the sphere: sees the back
  auto h = plugin_test::trace_embree(s.scene.get(), {r}, Api::Packet8)[0];
  ASSERT_TRUE(h.hit());
  EXPECT_NEAR(h.t, back_t(r), 1e-6);
  r.tnear = 0;
  r.tfar = float(front_t(r) - 0.01);  // ends before the sphere
  EXPECT_FALSE(plugin_test::trace_embree(s.scene.get(), {r}, Api::Single)[0].hit());
  EXPECT_FALSE(plugin_test::occluded_embree(s.scene.get(), {r}, Api::Packet16)[0]);
}

TEST(Device, EmbreeErrorsBecomeExceptions) {
  embree_quadrics::Device device;
  EXPECT_NO_THROW(device.check());
  RTCGeometry bad = rtcNewGeometry(device.get(), RTCGeometryType(9999));  // invalid argument
  EXPECT_EQ(bad, nullptr);
  try {
    device.check();
    ADD_FAILURE() << "check() should throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("Embree error"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(device.check()) << "check() clears the record";
}

TEST(Geometry, BadInputIsRejectedWithAMessage) {
  embree_quadrics::Device device;
  const quadrics::core::Model model = quadrics::test::sphere_model(3);
  EXPECT_THROW(quadrics::core::ModelTransform(0.0, {0, 0, 0}), std::runtime_error);
  EXPECT_THROW(embree_quadrics::QuadricGeometry(device.get(), nullptr), std::runtime_error);
  EXPECT_THROW(embree_quadrics::QuadricGeometry(device.get(), model, -1.0), std::runtime_error);
  EXPECT_THROW(
      embree_quadrics::QuadricGeometry(device.get(), std::filesystem::path("/nonexistent.qsm")),
      std::runtime_error);
  // Empty cells are dropped; primIDs index the non-empty ones.
  std::vector<quadrics::core::LeafCell> cells = model.cells();
  cells.insert(cells.begin(), quadrics::core::LeafCell{});
  embree_quadrics::QuadricGeometry g(device.get(), cells, model.transform);
  EXPECT_EQ(g.cells().size(), model.cells().size());
  // Moves keep the geometry usable.
  embree_quadrics::QuadricGeometry moved = std::move(g);
  embree_quadrics::Scene scene(device.get());
  moved.attach(scene.get());
  scene.commit();
  EXPECT_TRUE(plugin_test::trace_embree(scene.get(), {down_the_axis()}, Api::Single)[0].hit());
  device.check();
}

}  // namespace
