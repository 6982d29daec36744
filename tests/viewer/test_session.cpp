// The viewing session (viewer/src/session.cpp) on a saved analytic sphere model: background
// loading, progressive frames, screenshots equal to render() of the same view, settings, levels
// and scripts run against it (script.cpp's ScriptRunner).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>

#include "quadric_core/model.hpp"
#include "renderer/camera.hpp"
#include "renderer/embree_tracer.hpp"
#include "test_support/analytic_models.hpp"
#include "util/error.hpp"
#include "viewer/script.hpp"
#include "viewer/session.hpp"

namespace quadrics::viewer {
namespace {

namespace fs = std::filesystem;

class SessionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("quadrics_test_session_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::create_directories(dir_);
    model_ = dir_ / "sphere.qsm";
    core::save_model(model_, test::sphere_model(4));
  }
  void TearDown() override { fs::remove_all(dir_); }

  ViewOptions options() const {
    ViewOptions o;
    o.input = model_;
    o.width = 96, o.height = 64;
    o.spp = 4;
    o.threads = 2;
    return o;
  }
  ImageWriter writer() {
    return [this](const fs::path& p, const renderer::Framebuffer& fb, const Vec3&) {
      written_[p.string()] = fb;
    };
  }

  fs::path dir_, model_;
  std::map<std::string, renderer::Framebuffer> written_;
};

// What `quadrics render` does with the session's view (render_command.cpp): the same world,
// camera, lighting and options.
renderer::Framebuffer render_like(const Session& s, const renderer::CameraDesc& camera,
                                  std::optional<double> level, int ao, bool shadows) {
  renderer::WorldOptions wo;
  wo.default_error = level;
  const renderer::World world = renderer::load_world(s.scene(), wo);
  const renderer::EmbreeTracer tracer(world, 16, 0);
  const renderer::Camera cam(camera, s.width(), s.height());
  renderer::SceneDesc scene = s.scene();
  scene.ao.samples = ao;
  renderer::Lighting lighting = make_lighting(scene, cam, world.bounds);
  if (!shadows)
    for (auto& l : lighting.lights) l.shadows = false;
  renderer::RenderOptions o;
  o.width = s.width(), o.height = s.height(), o.spp = s.scene().image.spp;
  o.aov = s.aov();
  o.progress = false;
  renderer::RenderStats stats;
  return renderer::render(world, tracer, cam, lighting, o, stats);
}

TEST_F(SessionTest, LoadsInTheBackgroundThenRefinesToTheFullFrame) {
  Session s(options(), writer());
  s.wait();
  ASSERT_TRUE(s.loaded());
  EXPECT_GT(s.functions(), 0u);
  ASSERT_TRUE(s.step());  // the first frame: 1 sample at a quarter of the size
  EXPECT_EQ(s.frame_stats().samples, 1);
  EXPECT_EQ(s.image().width, 24);
  int steps = 1;
  for (; !s.idle() && steps < 1000; ++steps) s.step();
  EXPECT_TRUE(s.idle());
  EXPECT_EQ(s.image().width, 96);
  EXPECT_EQ(s.frame_stats().samples, 4);
  EXPECT_GE(steps, 2);
  EXPECT_EQ(s.display_rgb().size(), std::size_t(96 * 64 * 3));
  EXPECT_NE(s.title().find("4/4 spp"), std::string::npos) << s.title();
}

// When the view comes to rest, its full-size first sample is traced a few tiles a step, as many
// as fit the frame budget (one here: a budget of a nanosecond), so the window answers between
// them; the moving view's image stays shown until the last tile, and the resting frame is
// render()'s.
TEST_F(SessionTest, AResolvedViewsFirstSampleIsTracedInParts) {
  ViewOptions o = options();
  o.frame_budget = 1e-9;
  Session s(o, writer());
  s.wait();
  ASSERT_TRUE(s.loaded());
  ASSERT_TRUE(s.step());  // the first frame: a quarter of the size (its cost is not known yet)
  EXPECT_EQ(s.image().width, 24);
  int parts = 0;
  while (!s.step()) {
    ASSERT_LT(++parts, 100);
    EXPECT_EQ(s.image().width, 24);  // still the moving frame
  }
  EXPECT_EQ(parts, 6 * 4 - 1);  // 96 x 64 is 6 x 4 tiles: the last part shows the frame
  EXPECT_EQ(s.image().width, 96);
  EXPECT_EQ(s.frame_stats().samples, 1);
  while (!s.idle()) s.step();
  const renderer::Framebuffer reference =
      render_like(s, s.camera().camera(), s.level(), s.ao(), s.shadows());
  EXPECT_EQ(s.image().rgb, reference.rgb);
  EXPECT_EQ(s.image().alpha, reference.alpha);
}

// The kD-tree reference traces the first frames of a quadrics input while Embree builds; a mesh
// (which the reference cannot trace) waits for Embree.
TEST_F(SessionTest, TheReferenceTracesFirstWhileEmbreeBuilds) {
  Session s(options(), writer());
  s.wait_loaded();
  EXPECT_NE(s.title().find("| kdtree |"), std::string::npos) << s.title();
  EXPECT_TRUE(s.step());
  s.wait();
  EXPECT_NE(s.title().find("| embree |"), std::string::npos) << s.title();
  EXPECT_EQ(s.tracer(), TracerKind::Embree);
  ViewOptions o = options();
  o.input = dir_ / "tet.off";
  std::ofstream(o.input) << "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n"
                            "3 1 2 3\n";
  Session mesh(o, writer());
  mesh.wait_loaded();
  EXPECT_NE(mesh.title().find("| embree |"), std::string::npos) << mesh.title();
  EXPECT_TRUE(mesh.levels().empty());
}

TEST_F(SessionTest, ScreenshotsEqualARenderOfTheSameView) {
  Session s(options(), writer());
  s.wait();
  s.camera().orbit(40, 15);
  s.view_changed();
  s.step();  // a moving frame; the screenshot finishes the frame at full size
  s.apply(Action::AovNormal);
  s.apply(Action::ToggleShadows);
  const std::string command = s.screenshot(dir_ / "a.exr");
  ASSERT_EQ(written_.count((dir_ / "a.exr").string()), 1u);
  const renderer::Framebuffer& shot = written_[(dir_ / "a.exr").string()];
  const renderer::Framebuffer ref = render_like(s, s.camera().camera(), s.level(), 0, false);
  EXPECT_EQ(shot.rgb, ref.rgb);
  EXPECT_EQ(shot.alpha, ref.alpha);
  EXPECT_EQ(shot.depth, ref.depth);
  EXPECT_EQ(shot.cell, ref.cell);
  EXPECT_NE(command.find(" --aov normal "), std::string::npos) << command;
  EXPECT_NE(command.find(" --no-shadows"), std::string::npos) << command;
  EXPECT_NE(command.find(" --spp 4 "), std::string::npos) << command;
  EXPECT_NE(command.find(" --eye "), std::string::npos) << command;
}

// The analytic model's inner nodes have error 1 (normalized units), its leaves 0: level 1 cuts
// it at the root, every stored level below at the leaves (one level: the finer thesis levels
// and the finest cut, with as many functions, are dropped).
TEST_F(SessionTest, LevelsStepThroughTheStoredHierarchy) {
  ViewOptions o = options();
  o.error = 1;
  Session s(o, writer());
  s.wait();
  ASSERT_TRUE(s.loaded());
  ASSERT_EQ(s.levels().size(), 2u);
  EXPECT_EQ(s.level(), std::optional<double>(1));
  EXPECT_EQ(s.functions(), 1u);
  s.apply(Action::Coarser);  // already the coarsest: stays
  s.wait();
  EXPECT_EQ(s.level(), std::optional<double>(1));
  s.apply(Action::Finer);
  s.wait();
  EXPECT_EQ(s.level(), std::optional<double>(0.3));
  EXPECT_GT(s.functions(), 1u);
  EXPECT_NE(s.title().find("error 0.3"), std::string::npos) << s.title();
  EXPECT_TRUE(s.step());
  s.apply(Action::Coarser);
  s.wait();
  EXPECT_EQ(s.functions(), 1u);
}

TEST_F(SessionTest, TracerToggleAndBadTracerInputKeepTheView) {
  Session s(options(), writer());
  s.wait();
  s.apply(Action::ToggleTracer);
  s.wait();
  EXPECT_EQ(s.tracer(), TracerKind::KdTree);
  EXPECT_NE(s.title().find("kdtree"), std::string::npos);
  EXPECT_TRUE(s.step());
}

// A missing file is refused at once, a corrupt one by the background load.
// The kD-tree reference cannot trace a mesh: the t key says so, naming the tracer, and the view
// stays on Embree.
TEST_F(SessionTest, AnUnsupportedTracerKeepsTheView) {
  ViewOptions o = options();
  o.input = dir_ / "tet.off";
  std::ofstream(o.input) << "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n"
                            "3 1 2 3\n";
  Session s(o, writer());
  s.wait();
  s.apply(Action::ToggleTracer);
  try {
    s.wait();
    FAIL() << "no error";
  } catch (const quadrics::Error& e) {
    EXPECT_NE(std::string(e.what()).find("view: tracer kdtree: "), std::string::npos) << e.what();
  }
  EXPECT_EQ(s.tracer(), TracerKind::Embree);
  EXPECT_NE(s.last_error().find("not mesh"), std::string::npos) << s.last_error();
  EXPECT_TRUE(s.step());
}

TEST_F(SessionTest, BadInputFailsAsRenderDoes) {
  ViewOptions o = options();
  o.input = dir_ / "missing.qsm";
  EXPECT_THROW(Session(o, writer()), quadrics::Error);
  o.input = dir_ / "x.txt";
  EXPECT_THROW(Session(o, writer()), quadrics::Error);
  { std::ofstream(dir_ / "bad.qsm") << "QSM"; }
  o.input = dir_ / "bad.qsm";
  Session s(o, writer());
  try {
    s.wait();
    FAIL() << "no error";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("bad.qsm: "), std::string::npos) << e.what();
  }
}

TEST_F(SessionTest, ScriptsDriveTheSession) {
  Session s(options(), writer());
  const Script script = parse_script(
      "orbit 30 10\nframes 2\nspin 3 10\nkey 4\nzoom 0.9\nscreenshot b.png\nkey q\n"
      "screenshot c.png\n",
      "s.txt", dir_);
  run_headless(s, script);
  EXPECT_EQ(written_.count((dir_ / "b.png").string()), 1u);
  EXPECT_EQ(written_.count((dir_ / "c.png").string()), 0u);  // after quit
  EXPECT_EQ(s.aov(), renderer::Aov::Kind);
  const renderer::Framebuffer ref = render_like(s, s.camera().camera(), s.level(), 0, true);
  EXPECT_EQ(written_[(dir_ / "b.png").string()].rgb, ref.rgb);
}

TEST_F(SessionTest, ScriptErrorsNameTheLine) {
  Session s(options(), writer());
  const Script script = parse_script("camera 0 0 0 0 0 0\n", "s.txt", dir_);
  try {
    run_headless(s, script);
    FAIL();
  } catch (const quadrics::Error& e) {
    EXPECT_EQ(std::string(e.what()), "s.txt: line 1: camera: eye and look_at coincide");
  }
}

}  // namespace
}  // namespace quadrics::viewer
