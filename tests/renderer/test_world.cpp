// Loading a scene's geometry (renderer/src/world.cpp): what is shared between objects.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "quadric_core/model.hpp"
#include "renderer/scene_desc.hpp"
#include "renderer/world.hpp"
#include "test_support/analytic_models.hpp"

namespace quadrics::renderer {
namespace {

// Objects naming the same model file at the same level share one CellSet and one blender: the
// cells exist once, however many objects place them. Another level is another cut (level 1
// cuts the synthetic tree at its root, whose error is 1 in normalized units).
TEST(World, ObjectsOfOneModelAndLevelShareTheirCells) {
  const auto dir = std::filesystem::temp_directory_path() / "quadrics_test_world";
  std::filesystem::create_directories(dir);
  core::save_model(dir / "sphere.qsm", test::sphere_model(5));
  const std::string scene = R"({"objects": [
    {"type": "quadrics", "file": "sphere.qsm", "error": 0.01},
    {"type": "quadrics", "file": "sphere.qsm", "error": 0.01, "transform": {"translate": [2, 0, 0]}},
    {"type": "quadrics", "file": "sphere.qsm", "error": 1}]})";
  const World w = load_world(parse_scene(scene, "shared.json", dir), WorldOptions{});
  ASSERT_EQ(w.prototypes.size(), 3u);
  const Prototype &a = w.prototypes[0], &b = w.prototypes[1], &c = w.prototypes[2];
  EXPECT_EQ(a.cells.get(), b.cells.get());
  EXPECT_EQ(a.blender.get(), b.blender.get());
  ASSERT_NE(a.blender, nullptr);
  EXPECT_NE(a.cells.get(), c.cells.get());
  EXPECT_GT(a.cells->size(), c.cells->size());
  // Counted once: the geometry bytes are those of the two distinct cuts and blenders.
  EXPECT_EQ(w.geometry_bytes, a.cells->memory_bytes() + a.blender->memory_bytes() +
                                  c.cells->memory_bytes() + c.blender->memory_bytes());
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace quadrics::renderer
