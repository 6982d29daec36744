#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "renderer/scene_desc.hpp"

namespace quadrics {
namespace {

// A scratch directory with a (tiny) mesh and model file for scenes to reference: the parser
// checks that files exist but does not load them.
class SceneParser : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("quadrics_scene_test_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
    std::ofstream(dir_ / "tri.off") << "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    std::ofstream(dir_ / "m.qsm") << "not read by the parser";
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  renderer::SceneDesc parse(const std::string& text) {
    return renderer::parse_scene(text, "x.json", dir_);
  }

  // The parser must throw, with exactly this message.
  void expect_error(const std::string& text, const std::string& message) {
    try {
      parse(text);
      ADD_FAILURE() << "no error for: " << text;
    } catch (const std::runtime_error& e) {
      EXPECT_EQ(std::string(e.what()), message) << "for: " << text;
    }
  }
  // The parser must throw with a message starting with `prefix`.
  void expect_error_prefix(const std::string& text, const std::string& prefix) {
    try {
      parse(text);
      ADD_FAILURE() << "no error for: " << text;
    } catch (const std::runtime_error& e) {
      EXPECT_EQ(std::string(e.what()).substr(0, prefix.size()), prefix)
          << "for: " << text << "\ngot: " << e.what();
    }
  }

  std::filesystem::path dir_;
};

const std::string kMesh = R"({"type": "mesh", "file": "tri.off"})";

TEST_F(SceneParser, AcceptsAFullScene) {
  const renderer::SceneDesc s = parse(R"({
    "camera": {"eye": [0, 1, 5], "look_at": [0, 0, 0], "up": [0, 1, 0], "fov": 35},
    "image": {"width": 320, "height": 200, "spp": 9, "background": [1, 1, 1]},
    "lights": [{"type": "directional", "direction": [0, -1, 0], "intensity": 2},
               {"type": "point", "position": [1, 2, 3], "color": [1, 0.5, 0.5], "shadows": false}],
    "ambient": 0.2, "ao": {"samples": 8, "distance": 0.5},
    "materials": {"clay": {"color": [0.5, 0.4, 0.3], "specular": 0.1, "shininess": 20}},
    "objects": [
      {"type": "quadrics", "file": "m.qsm", "error": 0.002, "material": "clay",
       "transform": {"translate": [1, 0, 0], "scale": 2}},
      {"type": "mesh", "file": "tri.off", "smooth": false, "transform": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]},
      {"type": "plane", "size": 10, "material": {"color": [0.9, 0.9, 0.9]}},
      {"type": "sphere", "center": [0, 1, 0], "radius": 0.5},
      {"type": "instances", "object": {"type": "quadrics", "file": "m.qsm"},
       "grid": {"count": [10, 1, 100], "spacing": [1, 0, 1], "random_yaw": true, "seed": 3}}
    ]})");
  EXPECT_EQ(s.image.width, 320);
  EXPECT_EQ(s.image.spp, 9);
  ASSERT_EQ(s.lights.size(), 2u);
  EXPECT_EQ(s.lights[1].type, renderer::LightType::Point);
  EXPECT_FALSE(s.lights[1].shadows);
  EXPECT_EQ(s.ao.samples, 8);
  ASSERT_EQ(s.objects.size(), 5u);
  EXPECT_EQ(s.objects[0].shape.type, renderer::ShapeType::Quadrics);
  EXPECT_DOUBLE_EQ(*s.objects[0].shape.error, 0.002);
  EXPECT_DOUBLE_EQ(s.objects[0].material.color.x(), 0.5);
  EXPECT_EQ(s.objects[0].shape.file, dir_ / "m.qsm");
  // Scale first, then translate: (1, 1, 1) -> (3, 2, 2).
  const Vec3 p = s.objects[0].transforms[0] * Vec3(1, 1, 1);
  EXPECT_NEAR((p - Vec3(3, 2, 2)).norm(), 0, 1e-12);
  EXPECT_FALSE(s.objects[1].shape.smooth);
  EXPECT_DOUBLE_EQ(*s.objects[2].shape.size, 10);
  EXPECT_TRUE(s.objects[4].instanced);
  EXPECT_EQ(s.objects[4].transforms.size(), 1000u);
  EXPECT_EQ(s.objects[4].path, "objects[4]");
}

TEST_F(SceneParser, RotationOrderIsXThenYThenZ) {
  const renderer::SceneDesc s = parse(R"({"objects": [{"type": "mesh", "file": "tri.off",
      "transform": {"rotate": [90, 90, 0]}}]})");
  // x-rotation by 90 maps y to z; then y-rotation by 90 maps z to x.
  const Vec3 p = s.objects[0].transforms[0] * Vec3(0, 1, 0);
  EXPECT_NEAR((p - Vec3(1, 0, 0)).norm(), 0, 1e-12);
}

// Singular means flattening a direction, not being small or large: a scale by 1e-20 or 1e20 is a
// placement like any other (the renderer traces any scale in its render frame); it was called
// singular below |det| = 1e-12 (a scale of 1e-4).
TEST_F(SceneParser, SingularIsRelativeToTheTransformsScale) {
  for (const char* scale : {"1e-20", "1e-4", "1e20"}) {
    const renderer::SceneDesc s = parse(std::string(R"({"objects": [{"type": "mesh", "file":
        "tri.off", "transform": {"scale": )") +
                                        scale + "}}]}");
    EXPECT_EQ(s.objects[0].transforms[0] * Vec3(1, 0, 0), Vec3(std::stod(scale), 0, 0));
  }
  expect_error_prefix(
      R"({"objects": [{"type": "mesh", "file": "tri.off", "transform": [1e-20,1e-20,0,0, 0,0,1e-20,0, 0,0,0,0, 0,0,0,1]}]})",
      "x.json: objects[0].transform: singular transform (determinant 0)");
  expect_error_prefix(
      R"({"objects": [{"type": "mesh", "file": "tri.off", "transform": [1,1,0,0, 0,1e-13,0,0, 0,0,1,0, 0,0,0,1]}]})",
      "x.json: objects[0].transform: singular transform (determinant 1e-13)");
}

TEST_F(SceneParser, InstancesComposeOuterPlacementAndObjectTransforms) {
  const renderer::SceneDesc s = parse(R"({"objects": [{"type": "instances",
      "object": {"type": "mesh", "file": "tri.off", "transform": {"scale": 2}},
      "transforms": [{"translate": [1, 0, 0]}, {"translate": [0, 1, 0]}],
      "transform": {"translate": [0, 0, 5]}}]})");
  ASSERT_EQ(s.objects[0].transforms.size(), 2u);
  EXPECT_NEAR((s.objects[0].transforms[1] * Vec3(1, 1, 1) - Vec3(2, 3, 7)).norm(), 0, 1e-12);
}

TEST_F(SceneParser, RejectsMalformedScenes) {
  expect_error_prefix("{\"objects\": [", "x.json: invalid JSON: parse error");
  // A number beyond double range is nlohmann's out_of_range, which escaped unnamed (fuzz_scene).
  expect_error_prefix("{\"objects\": [], \"ambient\": 1e999}",
                      "x.json: invalid JSON: number overflow parsing '1e999'");
  expect_error("[]", "x.json: expected an object, got an array");
  expect_error("{}", "x.json: missing \"objects\"");
  expect_error(R"({"objects": []})", "x.json: objects: no objects");
  expect_error(R"({"objects": {}})", "x.json: objects: expected an array, got an object");
  expect_error_prefix(R"({"colour": 1, "objects": [)" + kMesh + "]}",
                      "x.json: colour: unknown key");
  expect_error(
      R"({"objects": [{"type": "mesh", "file": "tri.off", "transform": [1,0,0,0, 0,1,0,0, 0,0,1,0]}]})",
      "x.json: objects[0].transform: expected 16 numbers, got 12");
  expect_error(
      R"({"objects": [{"type": "mesh", "file": "tri.off", "transform": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,1,1]}]})",
      "x.json: objects[0].transform: not an affine matrix: the last row must be 0 0 0 1 "
      "(row-major)");
  expect_error_prefix(
      R"({"objects": [{"type": "mesh", "file": "tri.off", "transform": {"scale": 0}}]})",
      "x.json: objects[0].transform: singular transform");
  expect_error(
      R"({"objects": [{"type": "mesh", "file": "tri.off", "transform": {"matrix": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1], "scale": 2}}]})",
      "x.json: objects[0].transform: \"matrix\" cannot be combined with translate, rotate or "
      "scale");
  expect_error(
      R"({"objects": [{"type": "mesh", "file": "tri.off", "transform": {"translate": [1, "a", 0]}}]})",
      "x.json: objects[0].transform.translate[1]: expected a number, got a string");
  expect_error_prefix(
      R"({"objects": [{"type": "mesh", "file": "tri.off", "transform": {"shear": 1}}]})",
      "x.json: objects[0].transform.shear: unknown key");
  expect_error(R"({"objects": [)" + kMesh + R"(, {"type": "cube"}]})",
               "x.json: objects[1].type: unknown object type \"cube\" (expected quadrics, mesh, "
               "plane, sphere or instances)");
  expect_error(R"({"objects": [{"file": "tri.off"}]})", "x.json: objects[0]: missing \"type\"");
  expect_error(R"({"objects": [{"type": "mesh"}]})", "x.json: objects[0]: missing \"file\"");
  expect_error(R"({"objects": [{"type": "mesh", "file": "nope.off"}]})",
               "x.json: objects[0].file: no such file '" + (dir_ / "nope.off").string() + "'");
  expect_error_prefix(R"({"objects": [{"type": "mesh", "file": "tri.off", "colour": [1, 0, 0]}]})",
                      "x.json: objects[0].colour: unknown key (expected one of: type, file, "
                      "smooth, material, transform)");
  expect_error(R"({"objects": [{"type": "mesh", "file": "tri.off", "material": "gold"}]})",
               "x.json: objects[0].material: unknown material \"gold\"");
  expect_error(R"({"materials": {"m": {"color": [1, 1]}}, "objects": [)" + kMesh + "]}",
               "x.json: materials.m.color: expected 3 numbers, got 2");
  expect_error(R"({"objects": [{"type": "quadrics", "file": "m.qsm", "error": 2}]})",
               "x.json: objects[0].error: expected a fraction of the diagonal in [0, 1], got 2");
  expect_error(R"({"objects": [{"type": "sphere", "radius": -1}]})",
               "x.json: objects[0].radius: expected a positive number, got -1");
  expect_error(R"({"camera": {"eye": [0, 1]}, "objects": [)" + kMesh + "]}",
               "x.json: camera.eye: expected 3 numbers, got 2");
  expect_error(R"({"camera": {"fov": 180}, "objects": [)" + kMesh + "]}",
               "x.json: camera.fov: expected degrees in (0, 180), got 180");
  expect_error(R"({"camera": {"up": [0, 0, 0]}, "objects": [)" + kMesh + "]}",
               "x.json: camera.up: expected a non-zero direction");
  expect_error(R"({"image": {"width": "big"}, "objects": [)" + kMesh + "]}",
               "x.json: image.width: expected an integer, got a string");
  expect_error(R"({"image": {"spp": 0}, "objects": [)" + kMesh + "]}",
               "x.json: image.spp: expected an integer in [1, 4096], got 0");
  expect_error(
      R"({"lights": [{"type": "spot"}], "objects": [)" + kMesh + "]}",
      "x.json: lights[0].type: unknown light type \"spot\" (expected directional or point)");
  expect_error(R"({"lights": [{"type": "directional"}], "objects": [)" + kMesh + "]}",
               "x.json: lights[0]: missing \"direction\"");
  expect_error(R"({"objects": [{"type": "instances", "object": )" + kMesh + "}]}",
               "x.json: objects[0]: no placements: give \"transforms\" or \"grid\"");
  expect_error(R"({"objects": [{"type": "instances", "object": )" + kMesh +
                   R"(, "grid": {"count": [2, 0, 2]}}]})",
               "x.json: objects[0].grid.count[1]: expected an integer in [1, 10000], got 0");
  expect_error(
      R"({"objects": [{"type": "instances", "object": )" + kMesh + R"(, "transforms": [[1, 2]]}]})",
      "x.json: objects[0].transforms[0]: expected 16 numbers, got 2");
  expect_error(R"({"ao": {"samples": -1}, "objects": [)" + kMesh + "]}",
               "x.json: ao.samples: expected an integer in [0, 1024], got -1");
}

TEST_F(SceneParser, CommentsAreAllowedEverywhere) {
  EXPECT_NO_THROW(parse(
      R"({"comment": "a test", "objects": [{"comment": "x", "type": "mesh", "file": "tri.off"}]})"));
}

TEST_F(SceneParser, ShortcutInputs) {
  const renderer::SceneDesc m = renderer::scene_for_input(dir_ / "tri.off");
  ASSERT_EQ(m.objects.size(), 1u);
  EXPECT_EQ(m.objects[0].shape.type, renderer::ShapeType::Mesh);
  EXPECT_EQ(renderer::scene_for_input(dir_ / "m.qsm").objects[0].shape.type,
            renderer::ShapeType::Quadrics);
  EXPECT_THROW(renderer::scene_for_input(dir_ / "missing.off"), std::runtime_error);
  std::ofstream(dir_ / "a.txt") << "x";
  EXPECT_THROW(renderer::scene_for_input(dir_ / "a.txt"), std::runtime_error);
}

TEST(ShippedScenes, AllParse) {
  for (const auto& e : std::filesystem::directory_iterator(QUADRICS_SCENES_DIR)) {
    if (e.path().extension() != ".json") continue;
    SCOPED_TRACE(e.path().string());
    // Parsing checks the referenced files exist: the models are made by scenes/demo.sh, so a
    // missing .qsm is reported as such rather than as a format error.
    try {
      renderer::load_scene(e.path());
    } catch (const std::runtime_error& err) {
      const std::string what = err.what();
      EXPECT_NE(what.find("no such file"), std::string::npos) << what;
    }
  }
}

}  // namespace
}  // namespace quadrics
