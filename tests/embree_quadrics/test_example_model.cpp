// Writes the example's input model (used by the installed-package test through ctest).
#include <gtest/gtest.h>

#include <cstdlib>

#include "quadric_core/model.hpp"
#include "test_support/analytic_models.hpp"

namespace {

TEST(ExampleModel, WriteSphere) {
  const char* path = std::getenv("QUADRICS_EXAMPLE_MODEL");
  const quadrics::core::Model model = quadrics::test::sphere_model(8, {2.0, {-1, 0.5, -1}});
  const std::filesystem::path out =
      path ? std::filesystem::path(path)
           : std::filesystem::temp_directory_path() / "plugin_example_sphere.qsm";
  quadrics::core::save_model(out, model);
  const quadrics::core::Model back = quadrics::core::load_model(out);
  EXPECT_EQ(back.cells().size(), model.cells().size());
  if (!path) std::filesystem::remove(out);
}

}  // namespace
