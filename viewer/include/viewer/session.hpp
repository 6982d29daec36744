#pragma once
// One viewing session of `quadrics view`: the input loaded into a renderer::World and a tracer
// (on a background thread), the camera, the view settings (AOV, error level, shadows, AO,
// tracer) and the progressive image. The window (window.hpp) and scripts (script.hpp) drive it;
// it owns no window and no GL, so headless runs and tests use it as it is.
//
// Progressive refinement: every change of the camera or of a setting starts the frame again
// with 1 sample per pixel, at a fraction of the resolution when a full frame would take longer
// than the frame budget; once nothing changes the frame is traced at full size (its first
// sample a few tiles a step, renderer::render_pass_part, the moving view's image shown until
// it is whole) and gathers samples, as many per step as fit the budget, up to `spp`. Samples
// come from renderer::render_samples, so the complete frame is `quadrics render --spp spp` of
// the same view, bit for bit (screenshots finish the frame first, and print that command).
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <future>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "renderer/render.hpp"
#include "renderer/scene_desc.hpp"
#include "renderer/tracer.hpp"
#include "renderer/world.hpp"
#include "viewer/camera_control.hpp"
#include "viewer/keys.hpp"

namespace quadrics::viewer {

enum class TracerKind { Embree, KdTree };
const char* to_string(TracerKind t);  // "embree", "kdtree": render's --tracer values

// The command line of `quadrics view`: what `quadrics render` also takes means the same.
struct ViewOptions {
  std::filesystem::path input;
  std::optional<int> width, height;  // default 1280 x 720
  int spp = 16;                      // samples a resting view gathers
  int threads = 0;                   // 0 = all cores
  std::optional<double> error;       // error level of quadrics objects that set none
  TracerKind tracer = TracerKind::Embree;
  renderer::Aov aov = renderer::Aov::Color;
  std::optional<int> ao;  // AO samples (0 = off); the AO key turns it on with kDefaultAo
  std::optional<double> ao_distance;
  bool shadows = true, ground = false, blend = true;
  double blend_margin = core::Blend::kMarginFraction;
  std::uint64_t seed = 0;
  std::optional<Vec3> eye, look_at, up;
  std::optional<double> fov;
  double frame_budget = 0.05;  // seconds a frame may take while the view moves
};
inline constexpr int kDefaultAo = 8;

// Writes an image file (quadrics-render passes image_io::write_image): the viewer itself does not
// link OpenImageIO.
using ImageWriter = std::function<void(const std::filesystem::path&, const renderer::Framebuffer&,
                                       const Vec3& background)>;

// What the title bar shows.
struct FrameStats {
  double seconds = 0;         // the last step's tracing time
  double mrays = 0;           // its Mrays/s
  int samples = 0;            // samples in the shown image
  int width = 0, height = 0;  // its size (smaller than the view while moving, at times)
};

// While a world is being loaded: what is being done and since when.
struct LoadProgress {
  std::string stage;    // "reading and cutting models" or "building the BVH"
  double fraction = 0;  // 0 .. 1, by stage (the stages do not report finer progress)
  double seconds = 0;
};

class Session {
 public:
  // Parses the input's scene (a bad scene file, extension or option throws quadrics::Error
  // here) and starts loading it in the background. `writer` writes screenshots.
  Session(ViewOptions options, ImageWriter writer);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  // --- loading
  // True once a world is shown; rethrows the first load's error (bad input), and throws
  // quadrics::Error when a later load fails (a level or tracer the input cannot have).
  bool loaded();
  bool loading() const { return job_.valid(); }
  bool has_world() const { return world_ != nullptr; }  // loaded() without polling or throwing
  LoadProgress progress() const;
  // Blocks until no load is running (rethrowing as loaded() does).
  void wait();
  // Blocks until a world is shown (the first load, which may be the kD-tree reference's while
  // Embree builds on).
  void wait_loaded();

  // --- input
  CameraControl& camera() { return *control_; }  // after loaded(); call view_changed() after
  void view_changed() { dirty_ = true; }
  // Applies a key's action. Screenshots go to the next free view_NNNN.png / .exr in the
  // current directory. Returns false for Quit.
  bool apply(Action action);
  void set_size(int width, int height);  // the view's size in pixels (>= 1)

  // --- rendering
  // Traces the next step of the progressive frame (nothing when the frame is complete or no
  // world is loaded yet). Returns true when image() changed.
  bool step();
  bool idle() const;  // complete and no load running: nothing to do until the input changes
  const renderer::Framebuffer& image() const { return image_; }
  const FrameStats& frame_stats() const { return stats_; }
  // The shown image as 8-bit sRGB over the background, rows top to bottom (the texture).
  std::vector<std::uint8_t> display_rgb() const;
  void display_rgb(std::vector<std::uint8_t>& out) const;  // into `out`, resized (the window's)
  // Finishes the frame at full size with all spp samples, writes it to `path` (.png, .jpg or
  // .exr) and returns the `quadrics render` command line that writes the same image.
  std::string screenshot(const std::filesystem::path& path);
  // The `quadrics render` command that renders the current view to `output`.
  std::string render_command(const std::filesystem::path& output) const;

  // --- state, for the title bar and tests
  std::string title() const;
  int width() const { return width_; }
  int height() const { return height_; }
  const renderer::SceneDesc& scene() const { return scene_; }
  // The current level (nullopt: each model's finest cut) and the stored levels to step
  // through, coarsest first; the functions (fitted cells) of the current cut.
  std::optional<double> level() const { return levels_.empty() ? options_.error : levels_[level_]; }
  const std::vector<std::optional<double>>& levels() const { return levels_; }
  std::size_t functions() const;
  renderer::Aov aov() const { return aov_; }
  bool shadows() const { return shadows_; }
  int ao() const { return ao_; }
  TracerKind tracer() const { return tracer_; }
  // Seconds from the session's start to its first image (nullopt before it), and what the
  // first load took: reading and cutting the models, then building the tracer (`--stats`).
  std::optional<double> first_image_seconds() const { return first_image_seconds_; }
  double world_seconds() const;
  double tracer_seconds() const;
  // An empty string, or what went wrong in the last level or tracer change (kept: the view
  // stays on the previous one).
  const std::string& last_error() const { return last_error_; }

  struct Loaded;    // a world and its tracer, built by the background job
  struct JobState;  // the job's stage, for progress()

 private:
  renderer::RenderOptions render_options(int width, int height) const;
  renderer::Lighting lighting(const renderer::Camera& camera) const;
  void start_load(std::optional<double> level, TracerKind tracer);
  void install(std::shared_ptr<Loaded> loaded);
  void init_levels();
  void restart_frame(bool full_size);
  void trace(int samples);
  bool trace_first_pass_part();
  void show(std::chrono::steady_clock::time_point t0, const renderer::RenderStats& rs);
  std::filesystem::path next_screenshot(const char* extension) const;

  ViewOptions options_;
  ImageWriter writer_;
  renderer::SceneDesc scene_;
  std::shared_ptr<renderer::FileCache> files_;  // used by one load job at a time
  std::shared_ptr<const Loaded> world_;
  std::future<std::shared_ptr<Loaded>> job_;
  std::shared_ptr<JobState> job_state_;
  std::pair<std::optional<double>, TracerKind> job_request_;  // what the job loads
  bool kdtree_first_ = false;  // the first load is the kD-tree reference's, Embree's pending
  std::optional<std::pair<std::optional<double>, TracerKind>> pending_;  // wanted after the job

  std::unique_ptr<CameraControl> control_;
  int width_ = 1280, height_ = 720;
  renderer::Aov aov_;
  bool shadows_ = true;
  int ao_ = 0, ao_on_ = kDefaultAo;
  TracerKind tracer_;
  std::vector<std::optional<double>> levels_;
  std::size_t level_ = 0;
  std::string last_error_;

  bool dirty_ = true;
  std::unique_ptr<renderer::Accumulation> acc_;
  renderer::CameraDesc acc_camera_;
  renderer::Framebuffer image_;
  FrameStats stats_;
  double seconds_per_pixel_sample_ = 0;  // measured: the frame budget's yardstick
  std::vector<std::uint8_t> srgb_;       // linear [0, 1] in 4096 steps -> 8-bit sRGB
  std::chrono::steady_clock::time_point created_ = std::chrono::steady_clock::now();
  std::optional<double> first_image_seconds_;
};

}  // namespace quadrics::viewer
