// Loading a scene's geometry (renderer/src/world.cpp): what is shared between objects.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>

#include "quadric_core/model.hpp"
#include "renderer/scene_desc.hpp"
#include "renderer/world.hpp"
#include "test_support/analytic_models.hpp"

namespace quadrics::renderer {
namespace {

// Objects naming the same model file at the same level and blend share one CellSet: the cells
// and their blend exist once, however many objects place them. Another level is another cut
// (level 1 cuts the synthetic tree at its root, whose error is 1 in normalized units), and so is
// the same level clipped ("blend": false).
TEST(World, ObjectsOfOneModelAndLevelShareTheirCells) {
  const auto dir = std::filesystem::temp_directory_path() / "quadrics_test_world";
  std::filesystem::create_directories(dir);
  core::save_model(dir / "sphere.qsm", test::sphere_model(5));
  const std::string scene = R"({"objects": [
    {"type": "quadrics", "file": "sphere.qsm", "error": 0.01},
    {"type": "quadrics", "file": "sphere.qsm", "error": 0.01, "transform": {"translate": [2, 0, 0]}},
    {"type": "quadrics", "file": "sphere.qsm", "error": 1},
    {"type": "quadrics", "file": "sphere.qsm", "error": 0.01, "blend": false}]})";
  const World w = load_world(parse_scene(scene, "shared.json", dir), WorldOptions{});
  ASSERT_EQ(w.prototypes.size(), 4u);
  const Prototype &a = w.prototypes[0], &b = w.prototypes[1], &c = w.prototypes[2],
                  &d = w.prototypes[3];
  EXPECT_EQ(a.cells.get(), b.cells.get());
  ASSERT_NE(a.cells->blend(), nullptr);
  EXPECT_NE(a.cells.get(), c.cells.get());
  EXPECT_GT(a.cells->size(), c.cells->size());
  EXPECT_NE(a.cells.get(), d.cells.get());
  EXPECT_EQ(d.cells->blend(), nullptr);
  // The same fitted cells; the blended set adds a filler per empty leaf.
  auto fitted = [](const core::CellSet& s) {
    return std::count_if(s.cells().begin(), s.cells().end(), [](const core::LeafCell& c) {
      return c.surface.kind != core::CellKind::Filler;
    });
  };
  EXPECT_EQ(std::size_t(fitted(*d.cells)), d.cells->size());
  EXPECT_EQ(fitted(*d.cells), fitted(*a.cells));
  // Counted once: the geometry bytes are those of the three distinct cuts (blends included).
  EXPECT_EQ(w.geometry_bytes,
            a.cells->memory_bytes() + c.cells->memory_bytes() + d.cells->memory_bytes());
  EXPECT_LT(d.cells->memory_bytes(), a.cells->memory_bytes());
  std::filesystem::remove_all(dir);
}

// A FileCache reads each file once across loads (the viewer's level changes), and a world
// loaded through it is the world load_world loads without one.
TEST(World, LoadsThroughAFileCacheGiveTheSameWorldAndReadOnce) {
  const auto dir = std::filesystem::temp_directory_path() / "quadrics_test_world_cache";
  std::filesystem::create_directories(dir);
  core::save_model(dir / "sphere.qsm", test::sphere_model(5));
  const std::string text = R"({"objects": [{"type": "quadrics", "file": "sphere.qsm"}]})";
  const SceneDesc scene = parse_scene(text, "cache.json", dir);
  FileCache files;
  WorldOptions fine, coarse;
  coarse.default_error = 1;
  const World a = load_world(scene, fine, files);
  const World b = load_world(scene, coarse, files);
  const World c = load_world(scene, fine, files);
  EXPECT_EQ(a.prototypes[0].model.get(), b.prototypes[0].model.get());  // read once
  EXPECT_EQ(a.prototypes[0].cells.get(), c.prototypes[0].cells.get());  // cut once
  EXPECT_NE(a.prototypes[0].cells.get(), b.prototypes[0].cells.get());
  EXPECT_EQ(c.geometry_bytes, a.geometry_bytes);
  const World plain = load_world(scene, coarse);
  ASSERT_EQ(plain.prototypes[0].cells->size(), b.prototypes[0].cells->size());
  EXPECT_EQ(plain.bounds.lo, b.bounds.lo);
  EXPECT_EQ(plain.bounds.hi, b.bounds.hi);
  EXPECT_EQ(plain.geometry_bytes, b.geometry_bytes);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace quadrics::renderer
