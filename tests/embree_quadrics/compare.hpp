#pragma once
// Embree plugin vs the kD-tree reference tracer on one model: primary rays and shadow rays,
// and exact agreement of every Embree entry point.
#include <gtest/gtest.h>

#include <cmath>
#include <optional>

#include "embree_quadrics/embree_quadrics.hpp"
#include "trace_helpers.hpp"

namespace plugin_test {

struct Agreement {
  std::size_t rays = 0, both_hit = 0, hit_mismatch = 0, prim_mismatch = 0, t_mismatch = 0;
  std::size_t shadow_rays = 0, shadow_mismatch = 0, shadow_occluded = 0;
};

// Shadow rays from the reference hit points toward a point light above the camera.
inline std::vector<TestRay> shadow_rays(
    const std::vector<TestRay>& primary,
    const std::vector<std::optional<quadrics::core::TracerHit>>& hits, const quadrics::Box3& box) {
  const double diag = box.diagonal();
  const std::array<double, 3> light{box.hi[0] + diag, box.hi[1] + 2 * diag, box.hi[2] + diag};
  std::vector<TestRay> out;
  for (std::size_t i = 0; i < primary.size(); ++i) {
    if (!hits[i]) continue;
    const TestRay& r = primary[i];
    TestRay s;
    const quadrics::Vec3 n = hits[i]->normal;
    quadrics::Vec3 p;
    for (int a = 0; a < 3; ++a) p[a] = r.org[a] + hits[i]->t * r.dir[a];
    const double side = n[0] * r.dir[0] + n[1] * r.dir[1] + n[2] * r.dir[2] < 0 ? 1 : -1;
    for (int a = 0; a < 3; ++a) {
      const double o = p[a] + side * n[a] * 1e-5 * diag;  // off the surface, on the camera side
      s.org[a] = float(o);
      s.dir[a] = float(light[a] - o);
    }
    s.tnear = 0;
    s.tfar = 1;
    out.push_back(s);
  }
  return out;
}

inline Agreement compare_with_reference(const quadrics::core::Model& model,
                                        std::optional<double> level, int width) {
  embree_quadrics::Device device("threads=1");
  embree_quadrics::QuadricGeometry geometry(device.get(), model, level);
  embree_quadrics::Scene scene(device.get());
  const unsigned geom_id = geometry.attach(scene.get());
  scene.commit();
  device.check();
  const quadrics::core::KdTreeTracer tracer(model, level);
  EXPECT_EQ(tracer.cells().size(), geometry.cells().size());

  const quadrics::Box3 box = geometry.bounds();
  const double diag = box.diagonal();
  const std::vector<TestRay> rays = camera_rays(box, width);
  const std::vector<TestHit> embree = trace_embree(scene.get(), rays, Api::Single);
  const auto reference = trace_kdtree(tracer, rays);

  Agreement a;
  a.rays = rays.size();
  for (std::size_t i = 0; i < rays.size(); ++i) {
    if (embree[i].hit() != reference[i].has_value()) {
      ++a.hit_mismatch;
      continue;
    }
    if (!reference[i]) continue;
    ++a.both_hit;
    EXPECT_EQ(embree[i].geom, geom_id);
    if (embree[i].prim != reference[i]->cell) ++a.prim_mismatch;
    if (std::abs(embree[i].t - reference[i]->t) > 1e-4 * diag) ++a.t_mismatch;
  }

  // Every Embree entry point returns bit-identical hits.
  for (Api api : {Api::Packet4, Api::Packet8, Api::Packet16, Api::Stream}) {
    const std::vector<TestHit> other = trace_embree(scene.get(), rays, api);
    std::size_t differ = 0;
    for (std::size_t i = 0; i < rays.size(); ++i) differ += !(other[i] == embree[i]);
    EXPECT_EQ(differ, 0u) << "api " << int(api) << " differs from rtcIntersect1";
  }

  const std::vector<TestRay> shadows = shadow_rays(rays, reference, box);
  a.shadow_rays = shadows.size();
  const std::vector<bool> occluded = occluded_embree(scene.get(), shadows, Api::Single);
  for (Api api : {Api::Packet4, Api::Packet8, Api::Packet16})
    EXPECT_TRUE(occluded_embree(scene.get(), shadows, api) == occluded) << "api " << int(api);
  for (std::size_t i = 0; i < shadows.size(); ++i) {
    const TestRay& s = shadows[i];
    const quadrics::Ray ray{{s.org[0], s.org[1], s.org[2]}, {s.dir[0], s.dir[1], s.dir[2]}};
    if (tracer.occluded(ray, s.tnear, s.tfar) != occluded[i]) ++a.shadow_mismatch;
    a.shadow_occluded += occluded[i];
  }
  device.check();
  return a;
}

inline void expect_agreement(const Agreement& a) {
  EXPECT_GT(a.both_hit, a.rays / 10) << "the view should see the model";
  EXPECT_LE(double(a.hit_mismatch), 1e-4 * double(a.rays));
  EXPECT_LE(double(a.prim_mismatch), 1e-4 * double(a.rays));
  EXPECT_EQ(a.t_mismatch, 0u);
  EXPECT_GT(a.shadow_rays, 0u);
  EXPECT_LE(double(a.shadow_mismatch), 1e-4 * double(a.shadow_rays))
      << a.shadow_occluded << " of " << a.shadow_rays << " occluded in Embree";
}

}  // namespace plugin_test
