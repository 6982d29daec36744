// Embree plugin vs kD-tree reference tracer on hand-built multi-cell models.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <memory>
#include <random>

#include "compare.hpp"
#include "quadric_core/cell_set.hpp"
#include "test_support/analytic_models.hpp"

namespace {

TEST(EmbreeVsKdTree, SphereFinestLeaves) {
  const plugin_test::Agreement a =
      plugin_test::compare_with_reference(quadrics::test::sphere_model(9), std::nullopt, 256);
  plugin_test::expect_agreement(a);
  EXPECT_EQ(a.hit_mismatch, 0u);
}

TEST(EmbreeVsKdTree, TwoSurfacesWithTransform) {
  const quadrics::core::ModelTransform t(2.5, {-1.0, 3.0, 0.25});
  const plugin_test::Agreement a =
      plugin_test::compare_with_reference(quadrics::test::two_surface_model(11, t), 0.0, 256);
  plugin_test::expect_agreement(a);
}

// Sharp-feature cells (the cube's corner functions, three sheets each), blended and clipped.
TEST(EmbreeVsKdTree, CubeOfCornerCells) {
  const quadrics::core::ModelTransform t(2.5, {-1.0, 3.0, 0.25});
  const quadrics::core::Model model = quadrics::test::cube_model(7, 0.3, t);
  const plugin_test::Agreement a = plugin_test::compare_with_reference(model, std::nullopt, 256);
  plugin_test::expect_agreement(a);
  EXPECT_EQ(a.hit_mismatch, 0u);
}

TEST(EmbreeVsKdTree, CoarseCutIsOneCell) {
  // Inner nodes of the synthetic models have error 1 (x diagonal): level 1 cuts at the root.
  const quadrics::core::Model model = quadrics::test::sphere_model(6);
  const quadrics::core::KdTreeTracer tracer(model, 1.0);
  ASSERT_EQ(tracer.cells().size(), 1u);
  const plugin_test::Agreement a = plugin_test::compare_with_reference(model, 1.0, 128);
  plugin_test::expect_agreement(a);
}

TEST(EmbreeVsKdTree, DefaultSetsAreBlended) {
  // The comparisons above run on the blended surface: both tracers' default cell sets blend.
  const quadrics::core::Model model = quadrics::test::sphere_model(6);
  embree_quadrics::Device device("threads=1");
  const embree_quadrics::QuadricGeometry geometry(device.get(), model);
  EXPECT_NE(geometry.cell_set()->blend(), nullptr);
  EXPECT_NE(quadrics::core::KdTreeTracer(model).cells().blend(), nullptr);
  EXPECT_EQ(quadrics::core::CellSet::cut(model, std::nullopt, false)->blend(), nullptr);
}

// Rays from outside aimed at the cells' faces, edges and corners near the surface (where the
// weights of several cells mix) of a model whose cells disagree: every Embree entry point
// against rtcIntersect1 bit for bit, and rtcIntersect1 against the kD-tree tracer on the same
// blended set: t, normal and u, v rounded to float bit for bit, same cell.
TEST(EmbreeVsKdTree, BlendedBandsBitwise) {
  const quadrics::core::ModelTransform transform(2.5, {-1.0, 3.0, 0.25});
  for (const int kind : {0, 1, 2}) {
    // 2: sharp-feature cells (each a max of three planes).
    const quadrics::core::Model model =
        kind == 0   ? quadrics::test::jittered_sphere_model(9, 1e-3, transform)
        : kind == 1 ? quadrics::test::two_surface_model(10, transform)
                    : quadrics::test::cube_model(8, 0.3, transform);
    const auto set = quadrics::core::CellSet::cut(model);
    ASSERT_NE(set->blend(), nullptr);
    embree_quadrics::Device device("threads=1");
    const embree_quadrics::QuadricGeometry geometry(device.get(), set);
    embree_quadrics::Scene scene(device.get());
    const unsigned geom_id = geometry.attach(scene.get());
    scene.commit();
    device.check();
    const quadrics::core::KdTreeTracer tracer(model, set);

    // The split planes of the cells, to aim at.
    std::vector<double> planes[3];
    for (const auto& c : set->cells())
      for (int a = 0; a < 3; ++a) planes[a].push_back(c.surface.box.lo[a]);
    for (auto& p : planes) {
      std::sort(p.begin(), p.end());
      p.erase(std::unique(p.begin(), p.end()), p.end());
    }
    std::mt19937_64 rng(std::uint64_t(kind + 1));
    std::normal_distribution<double> normal(0, 1);
    std::uniform_real_distribution<double> unit(0, 1);
    std::vector<plugin_test::TestRay> rays;
    const quadrics::Vec3 center{0.5, 0.5, 0.5};
    for (int n = 0; n < 40000; ++n) {
      quadrics::Vec3 u{normal(rng), normal(rng), normal(rng)};
      u.normalize();
      quadrics::Vec3 target = center + (0.35 + 0.02 * (unit(rng) - 0.5)) * u;
      for (int a = 0; a < 3; ++a) {
        if (a != n % 3 && rng() % 2) continue;  // snap one to three coordinates
        const auto& p = planes[a];
        auto it = std::lower_bound(p.begin(), p.end(), target[a]);
        if (it == p.end() || (it != p.begin() && target[a] - *(it - 1) < *it - target[a])) --it;
        target[a] = *it;
      }
      quadrics::Vec3 from{normal(rng), normal(rng), normal(rng)};
      const quadrics::Vec3 origin = center + 1.5 * from.normalized();
      plugin_test::TestRay r;
      for (int a = 0; a < 3; ++a) {
        r.org[a] = float(transform.to_input(origin[a], a));
        r.dir[a] = float((target[a] - origin[a]) * transform.scale());
      }
      rays.push_back(r);
    }
    const auto single = plugin_test::trace_embree(scene.get(), rays, plugin_test::Api::Single);
    for (const plugin_test::Api api : {plugin_test::Api::Packet4, plugin_test::Api::Packet8,
                                       plugin_test::Api::Packet16, plugin_test::Api::Stream}) {
      const auto other = plugin_test::trace_embree(scene.get(), rays, api);
      std::size_t differ = 0;
      for (std::size_t i = 0; i < rays.size(); ++i) differ += !(other[i] == single[i]);
      EXPECT_EQ(differ, 0u) << "api " << int(api) << " differs from rtcIntersect1";
    }
    const auto reference = plugin_test::trace_kdtree(tracer, rays);
    auto same = [](float a, double b) {
      return std::bit_cast<std::uint32_t>(a) == std::bit_cast<std::uint32_t>(float(b));
    };
    std::size_t hits = 0, hit_mismatch = 0, prim_mismatch = 0, t_mismatch = 0, n_mismatch = 0,
                uv_mismatch = 0;
    for (std::size_t i = 0; i < rays.size(); ++i) {
      if (single[i].hit() != reference[i].has_value()) {
        ++hit_mismatch;
        continue;
      }
      if (!reference[i]) continue;
      ++hits;
      EXPECT_EQ(single[i].geom, geom_id);
      const quadrics::core::TracerHit& h = *reference[i];
      prim_mismatch += single[i].prim != h.cell;
      t_mismatch += !same(single[i].t, h.t);
      n_mismatch += !same(single[i].ng[0], h.normal[0]) || !same(single[i].ng[1], h.normal[1]) ||
                    !same(single[i].ng[2], h.normal[2]);
      uv_mismatch += !same(single[i].u, h.u) || !same(single[i].v, h.v);
    }
    std::printf(
        "%s: %zu rays, %zu hits; vs kD-tree: %zu hit, %zu cell, %zu t, %zu normal, %zu uv "
        "mismatches\n",
        kind == 0   ? "jittered sphere"
        : kind == 1 ? "two surfaces"
                    : "cube of corner cells",
        rays.size(), hits, hit_mismatch, prim_mismatch, t_mismatch, n_mismatch, uv_mismatch);
    EXPECT_GT(hits, rays.size() / 2);
    EXPECT_EQ(hit_mismatch, 0u);
    EXPECT_EQ(prim_mismatch, 0u);
    EXPECT_EQ(t_mismatch, 0u);
    EXPECT_EQ(n_mismatch, 0u);
    EXPECT_EQ(uv_mismatch, 0u);
    device.check();
  }
}

}  // namespace
