// Embree plugin vs kD-tree reference tracer on hand-built multi-cell models.
#include <gtest/gtest.h>

#include "compare.hpp"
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

TEST(EmbreeVsKdTree, CoarseCutIsOneCell) {
  // Inner nodes of the synthetic models have error 1 (x diagonal): level 1 cuts at the root.
  const quadrics::core::Model model = quadrics::test::sphere_model(6);
  const quadrics::core::KdTreeTracer tracer(model, 1.0);
  ASSERT_EQ(tracer.cells().size(), 1u);
  const plugin_test::Agreement a = plugin_test::compare_with_reference(model, 1.0, 128);
  plugin_test::expect_agreement(a);
}

}  // namespace
