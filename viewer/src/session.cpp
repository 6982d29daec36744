// The viewing session (session.hpp): background loads, settings, the progressive frame.
#include "viewer/session.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <set>
#include <sstream>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "renderer/camera.hpp"
#include "renderer/embree_tracer.hpp"
#include "renderer/kdtree_scene_tracer.hpp"
#include "util/error.hpp"

namespace quadrics::viewer {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// The thesis's levels (table 5.2), as `quadrics info` lists them.
constexpr double kThesisLevels[] = {0.3, 0.2, 0.1, 0.05, 0.025, 0.013, 0.005, 0.003, 0.001};

std::unique_ptr<renderer::Tracer> make_tracer(TracerKind kind, const renderer::World& world,
                                              int threads) {
  if (kind == TracerKind::KdTree) return std::make_unique<renderer::KdTreeSceneTracer>(world);
  return std::make_unique<renderer::EmbreeTracer>(world, 16, threads);
}

// Fitted cells of the world's cuts, each cut counted once.
std::size_t count_functions(const renderer::World& world) {
  std::set<const core::CellSet*> seen;
  std::size_t n = 0;
  for (const renderer::Prototype& p : world.prototypes)
    if (p.model && seen.insert(p.cells.get()).second) n += p.model->counts(p.error).total();
  return n;
}

const char* aov_name(renderer::Aov aov) {
  switch (aov) {
    case renderer::Aov::Color:
      return "color";
    case renderer::Aov::Normal:
      return "normal";
    case renderer::Aov::Depth:
      return "depth";
    case renderer::Aov::Kind:
      return "kind";
    case renderer::Aov::Cells:
      return "cells";
  }
  return "color";
}

// %.17g: every double printed so that parsing it gives the same double back.
std::string exact(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}
// %g: for messages.
std::string brief(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}
std::string exact(const Vec3& v) { return exact(v.x()) + "," + exact(v.y()) + "," + exact(v.z()); }

// A word of a shell command line, quoted when it holds anything but safe characters.
std::string shell_word(const std::string& s) {
  const bool safe = !s.empty() && s.find_first_not_of(
                                      "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQR"
                                      "STUVWXYZ0123456789_-+=.,/:@%") == std::string::npos;
  if (safe) return s;
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

}  // namespace

const char* to_string(TracerKind t) { return t == TracerKind::KdTree ? "kdtree" : "embree"; }

struct Session::Loaded {
  std::optional<double> level;
  TracerKind tracer_kind = TracerKind::Embree;
  std::shared_ptr<const renderer::World> world;
  std::unique_ptr<renderer::Tracer> tracer;  // reads *world: declared after it, destroyed first
  std::size_t functions = 0;
  double world_seconds = 0, tracer_seconds = 0;
};

struct Session::JobState {
  std::atomic<int> stage{0};                 // 0 reading and cutting, 1 building the tracer
  std::atomic<std::int64_t> stage_start{0};  // Clock ticks
  Clock::time_point start = Clock::now();
};

Session::Session(ViewOptions options, ImageWriter writer)
    : options_(std::move(options)),
      writer_(std::move(writer)),
      files_(std::make_shared<renderer::FileCache>()),
      aov_(options_.aov),
      shadows_(options_.shadows),
      tracer_(options_.tracer) {
  if (options_.spp < 1) fail("--spp", "expected a count > 0");
  if (!(options_.frame_budget > 0)) fail("--budget-ms", "expected a time > 0");
  scene_ = renderer::scene_for_input(options_.input);
  width_ = options_.width.value_or(1280);
  height_ = options_.height.value_or(720);
  if (width_ < 1 || height_ < 1) fail("--width", "the view must be at least 1 x 1 pixels");
  // As `quadrics render` applies its options to the scene (render_command.cpp).
  scene_.image.width = width_, scene_.image.height = height_, scene_.image.spp = options_.spp;
  if (options_.ao) scene_.ao.samples = *options_.ao;
  if (options_.ao_distance) scene_.ao.distance = *options_.ao_distance;
  if (options_.eye) scene_.camera.eye = *options_.eye;
  if (options_.look_at) scene_.camera.look_at = *options_.look_at;
  if (options_.up) scene_.camera.up = *options_.up;
  if (options_.fov) scene_.camera.fov = *options_.fov;
  if (!(scene_.camera.up.norm() > 0)) fail("--up", "expected a non-zero vector");
  ao_ = scene_.ao.samples;
  if (ao_ > 0) ao_on_ = ao_;
  srgb_.resize(4097);
  for (std::size_t i = 0; i < srgb_.size(); ++i)
    srgb_[i] = static_cast<std::uint8_t>(
        std::lround(255 * renderer::srgb_encode(float(i) / float(srgb_.size() - 1))));
  // The first image without waiting for Embree: the kD-tree reference needs no BVH (the
  // plugin's surface boxes and Embree's build took 1.3 s of the 5M-point statue's first 2.6 s),
  // so it traces the first frames while Embree builds, when it can trace the scene (quadrics and
  // planes only). Embree then takes over, from the same world.
  const bool kdtree_can = std::all_of(scene_.objects.begin(), scene_.objects.end(), [](auto& o) {
    return o.shape.type == renderer::ShapeType::Quadrics ||
           o.shape.type == renderer::ShapeType::Plane;
  });
  if (tracer_ == TracerKind::Embree && kdtree_can) {
    kdtree_first_ = true;
    start_load(options_.error, TracerKind::KdTree);
    pending_ = {options_.error, TracerKind::Embree};
  } else {
    start_load(options_.error, tracer_);
  }
}

Session::~Session() {
  if (job_.valid()) job_.wait();
}

// One job at a time (the FileCache is not thread-safe): a request made while one runs waits in
// pending_, the latest request winning. A tracer change on the shown level reuses its world.
void Session::start_load(std::optional<double> level, TracerKind tracer) {
  if (job_.valid()) {
    pending_ = {level, tracer};
    return;
  }
  job_request_ = {level, tracer};
  auto state = std::make_shared<JobState>();
  state->stage_start = Clock::now().time_since_epoch().count();
  job_state_ = state;
  std::shared_ptr<const renderer::World> reuse;
  if (world_ && world_->level == level) reuse = world_->world;
  renderer::WorldOptions wo;
  wo.default_error = level;
  wo.ground = options_.ground;
  wo.blend = options_.blend;
  wo.blend_margin = options_.blend_margin;
  wo.up = scene_.camera.up;
  job_ = std::async(std::launch::async, [scene = scene_, wo, files = files_, reuse, level, tracer,
                                         threads = options_.threads, state] {
    const auto t0 = Clock::now();
    auto l = std::make_shared<Loaded>();
    l->level = level;
    l->tracer_kind = tracer;
    l->world =
        reuse ? reuse : std::make_shared<const renderer::World>(load_world(scene, wo, *files));
    l->world_seconds = seconds_since(t0);
    state->stage_start = Clock::now().time_since_epoch().count();
    state->stage = 1;
    l->tracer = make_tracer(tracer, *l->world, threads);
    l->tracer_seconds = seconds_since(t0) - l->world_seconds;
    l->functions = count_functions(*l->world);
    return l;
  });
}

bool Session::loaded() {
  if (job_.valid() && job_.wait_for(std::chrono::seconds(0)) == std::future_status::ready) {
    std::shared_ptr<Loaded> l;
    try {
      l = job_.get();
    } catch (const std::exception& e) {
      job_ = {};
      const auto wanted = pending_;
      pending_.reset();
      if (!world_ && kdtree_first_ && wanted) {  // not for the reference: load for Embree
        kdtree_first_ = false;
        start_load(wanted->first, wanted->second);
        return false;
      }
      if (!world_) throw;  // the input itself: the command fails with the load's error
      // A level or tracer the input cannot have: say so and stay where the view was.
      last_error_ = e.what();
      tracer_ = world_->tracer_kind;
      for (std::size_t i = 0; i < levels_.size(); ++i)
        if (levels_[i] == world_->level) level_ = i;
      const auto [level, tracer] = job_request_;
      std::string what = "view: ";
      if (tracer != world_->tracer_kind)
        what += std::string("tracer ") + to_string(tracer);
      else
        what += level ? "error level " + brief(*level) : std::string("the finest level");
      fail(what, e.what());
    }
    job_ = {};
    install(std::move(l));
    if (pending_) {
      const auto [level, tracer] = *pending_;
      pending_.reset();
      if (level != world_->level || tracer != world_->tracer_kind) start_load(level, tracer);
    }
  }
  return world_ != nullptr;
}

void Session::wait() {
  while (job_.valid()) {
    job_.wait();
    loaded();
  }
}

void Session::wait_loaded() {
  while (!loaded() && job_.valid()) job_.wait();
}

LoadProgress Session::progress() const {
  LoadProgress p;
  if (!job_state_) return p;
  const int stage = job_state_->stage;
  p.stage = stage == 0 ? "reading and cutting models" : "building the BVH";
  p.seconds = seconds_since(job_state_->start);
  const double in_stage =
      std::chrono::duration<double>(Clock::now().time_since_epoch() -
                                    Clock::duration(job_state_->stage_start.load()))
          .count();
  // No finer progress is reported inside a stage: each stage's half fills as 1 - e^(-t / 1 s).
  p.fraction = 0.5 * stage + 0.5 * (1 - std::exp(-std::max(in_stage, 0.0)));
  return p;
}

// Shows a loaded world. The first one also sets the levels and the home camera (framed on its
// bounds, as render frames it), whose errors name the options that set it, as render names them.
void Session::install(std::shared_ptr<Loaded> l) {
  const bool first = !world_;
  world_ = std::move(l);
  dirty_ = true;
  if (!first) return;
  init_levels();
  const renderer::CameraDesc home =
      frame_bounds(scene_.camera, world_->world->bounds, double(width_) / height_);
  try {
    const renderer::Camera check(home, width_, height_);
  } catch (const quadrics::Error& e) {
    std::string source;
    const auto add = [&](bool given, const char* name) {
      if (given) source += (source.empty() ? "" : ", ") + std::string(name);
    };
    add(options_.eye.has_value(), "--eye");
    add(options_.look_at.has_value(), "--look-at");
    add(options_.up.has_value(), "--up");
    add(options_.fov.has_value(), "--fov");
    fail(source.empty() ? options_.input.string() : source, e.what());
  }
  control_ = std::make_unique<CameraControl>(home);
}

// The levels [ and ] step through: the thesis's levels down to the finest model's own error,
// each model's own error, the starting level and the finest cut (no level).
void Session::init_levels() {
  std::vector<std::shared_ptr<const core::Model>> models;
  for (const renderer::Prototype& p : world_->world->prototypes)
    if (p.model && std::find(models.begin(), models.end(), p.model) == models.end())
      models.push_back(p.model);
  if (models.empty()) return;
  double finest = std::numeric_limits<double>::infinity();
  std::vector<double> errors;
  for (const auto& m : models) {
    finest = std::min(finest, m->options.error);
    errors.push_back(m->options.error);
  }
  for (double l : kThesisLevels)
    if (l >= finest) errors.push_back(l);
  if (options_.error) errors.push_back(*options_.error);
  std::sort(errors.begin(), errors.end(), std::greater<>());
  errors.erase(std::unique(errors.begin(), errors.end()), errors.end());
  std::vector<std::optional<double>> all(errors.begin(), errors.end());
  all.push_back(std::nullopt);
  const auto functions = [&](std::optional<double> level) {
    std::size_t n = 0;
    for (const auto& m : models) n += m->counts(level).total();
    return n;
  };
  // Runs of levels with as many functions are one cut (or as good as): each keeps one level,
  // the starting one if it is in the run, else the coarsest.
  for (std::size_t i = 0; i < all.size();) {
    const std::size_t n = functions(all[i]);
    std::size_t end = i + 1;
    while (end < all.size() && functions(all[end]) == n) ++end;
    const auto start = std::find(all.begin() + long(i), all.begin() + long(end), options_.error);
    levels_.push_back(start != all.begin() + long(end) ? *start : all[i]);
    i = end;
  }
  level_ = std::size_t(std::find(levels_.begin(), levels_.end(), options_.error) - levels_.begin());
}

std::size_t Session::functions() const { return world_ ? world_->functions : 0; }
double Session::world_seconds() const { return world_ ? world_->world_seconds : 0; }
double Session::tracer_seconds() const { return world_ ? world_->tracer_seconds : 0; }

bool Session::apply(Action action) {
  const auto set_aov = [&](renderer::Aov a) {
    aov_ = a;
    dirty_ = true;
  };
  const auto change_level = [&](int by) {
    if (levels_.empty()) {
      last_error_ = "the input has no quadrics: no error levels";
      std::fprintf(stderr, "view: %s\n", last_error_.c_str());
      return;
    }
    const long next = long(level_) + by;
    if (next < 0 || next >= long(levels_.size())) return;
    level_ = std::size_t(next);
    start_load(levels_[level_], tracer_);
  };
  const auto move = [&](auto&& f) {
    if (!control_) return;
    f(*control_);
    dirty_ = true;
  };
  switch (action) {
    case Action::AovColor:
      set_aov(renderer::Aov::Color);
      break;
    case Action::AovNormal:
      set_aov(renderer::Aov::Normal);
      break;
    case Action::AovDepth:
      set_aov(renderer::Aov::Depth);
      break;
    case Action::AovKind:
      set_aov(renderer::Aov::Kind);
      break;
    case Action::AovCells:
      set_aov(renderer::Aov::Cells);
      break;
    case Action::Coarser:
      change_level(-1);
      break;
    case Action::Finer:
      change_level(+1);
      break;
    case Action::ToggleShadows:
      shadows_ = !shadows_;
      dirty_ = true;
      break;
    case Action::ToggleAo:
      ao_ = ao_ > 0 ? 0 : ao_on_;
      dirty_ = true;
      break;
    case Action::ToggleTracer:
      tracer_ = tracer_ == TracerKind::Embree ? TracerKind::KdTree : TracerKind::Embree;
      start_load(level(), tracer_);
      break;
    case Action::ScreenshotPng:
    case Action::ScreenshotExr: {
      const auto path = next_screenshot(action == Action::ScreenshotPng ? ".png" : ".exr");
      const std::string command = screenshot(path);
      std::printf("view: wrote %s (%d spp); the same image: %s\n", path.string().c_str(),
                  options_.spp, command.c_str());
      std::fflush(stdout);
      break;
    }
    case Action::ResetCamera:
      move([](CameraControl& c) { c.reset(); });
      break;
    case Action::OrbitLeft:
      move([](CameraControl& c) { c.orbit(-kKeyOrbitDegrees, 0); });
      break;
    case Action::OrbitRight:
      move([](CameraControl& c) { c.orbit(kKeyOrbitDegrees, 0); });
      break;
    case Action::OrbitUp:
      move([](CameraControl& c) { c.orbit(0, kKeyOrbitDegrees); });
      break;
    case Action::OrbitDown:
      move([](CameraControl& c) { c.orbit(0, -kKeyOrbitDegrees); });
      break;
    case Action::ZoomIn:
      move([](CameraControl& c) { c.zoom(kKeyZoom); });
      break;
    case Action::ZoomOut:
      move([](CameraControl& c) { c.zoom(1 / kKeyZoom); });
      break;
    case Action::Help:
      std::fputs(key_help().c_str(), stdout);
      std::fflush(stdout);
      break;
    case Action::Quit:
      return false;
  }
  return true;
}

void Session::set_size(int width, int height) {
  width = std::max(width, 1), height = std::max(height, 1);
  if (width == width_ && height == height_) return;
  width_ = width, height_ = height;
  dirty_ = true;
}

renderer::RenderOptions Session::render_options(int width, int height) const {
  renderer::RenderOptions o;
  o.width = width, o.height = height, o.spp = options_.spp;
  o.aov = aov_;
  o.threads = options_.threads;
  o.progress = false;
  o.seed = options_.seed;
  return o;
}

// As render builds it for `--ao ao_` and, with shadows off, `--no-shadows`.
renderer::Lighting Session::lighting(const renderer::Camera& camera) const {
  renderer::Lighting l = make_lighting(scene_, camera, world_->world->bounds);
  l.ao_samples = ao_;
  if (!shadows_)
    for (renderer::LightDesc& light : l.lights) light.shadows = false;
  return l;
}

// A new frame of the current view. A moving view's frame is divided in size by d (1 to 8) so
// that one sample of it fits the frame budget, by the cost per pixel and sample measured so
// far; the very first frame, whose cost is unknown, is a quarter of the size.
void Session::restart_frame(bool full_size) {
  int d = 1;
  if (!full_size) {
    if (seconds_per_pixel_sample_ <= 0)
      d = 4;
    else
      d = int(std::ceil(std::sqrt(seconds_per_pixel_sample_ * double(width_) * double(height_) /
                                  options_.frame_budget)));
    d = std::clamp(d, 1, 8);
  }
  const renderer::RenderOptions o = render_options((width_ + d - 1) / d, (height_ + d - 1) / d);
  if (acc_)
    acc_->restart(o);
  else
    acc_ = std::make_unique<renderer::Accumulation>(o);
  acc_camera_ = control_->camera();
}

void Session::trace(int samples) {
  const auto t0 = Clock::now();
  const renderer::RenderOptions& o = acc_->options();
  const renderer::Camera camera(acc_camera_, o.width, o.height);
  renderer::RenderStats rs;
  const int added =
      render_samples(*world_->world, *world_->tracer, camera, lighting(camera), samples, *acc_, rs);
  if (added > 0 && rs.seconds > 0)
    seconds_per_pixel_sample_ = rs.seconds / (double(added) * double(o.width) * double(o.height));
  show(t0, rs);
}

// The full-size frame's first sample, as many tiles a step as fit the frame budget: the window
// answers between them (one step of the whole sample took 0.3-0.4 s on the bunny at 1280x720).
// The moving view's image stays shown until every tile has its sample.
bool Session::trace_first_pass_part() {
  const auto t0 = Clock::now();
  const renderer::RenderOptions& o = acc_->options();
  const renderer::Camera camera(acc_camera_, o.width, o.height);
  constexpr double kTilePixels = renderer::kTileSize * renderer::kTileSize;
  const double per_tile = seconds_per_pixel_sample_ * kTilePixels;
  const int tiles =
      per_tile > 0 ? int(std::clamp(options_.frame_budget / per_tile, 1.0, double(acc_->tiles())))
                   : acc_->tiles();
  renderer::RenderStats rs;
  const int traced =
      render_pass_part(*world_->world, *world_->tracer, camera, lighting(camera), tiles, *acc_, rs);
  if (traced > 0 && rs.seconds > 0)
    seconds_per_pixel_sample_ = rs.seconds / (double(traced) * kTilePixels);
  if (acc_->samples() == 0) return false;  // the pass goes on: the image is unchanged
  show(t0, rs);
  return true;
}

// The accumulated frame becomes the shown image; its last step's time and throughput go to the
// title bar.
void Session::show(Clock::time_point t0, const renderer::RenderStats& rs) {
  const renderer::RenderOptions& o = acc_->options();
  acc_->resolve(image_);
  stats_.seconds = seconds_since(t0);
  stats_.mrays = rs.seconds > 0 ? double(rs.rays()) * 1e-6 / rs.seconds : 0;
  stats_.samples = acc_->samples();
  stats_.width = o.width, stats_.height = o.height;
  if (!first_image_seconds_) first_image_seconds_ = seconds_since(created_);
}

bool Session::step() {
  if (!loaded()) return false;
  if (dirty_) {
    dirty_ = false;
    restart_frame(false);
    trace(1);
    return true;
  }
  const renderer::RenderOptions& o = acc_->options();
  if (o.width != width_ || o.height != height_) {  // the view came to rest: full size
    restart_frame(true);
    return trace_first_pass_part();
  }
  if (acc_->samples() == 0) return trace_first_pass_part();
  if (acc_->complete()) return false;
  const double per_sample = seconds_per_pixel_sample_ * double(o.width) * double(o.height);
  int n = per_sample > 0 ? int(options_.frame_budget / per_sample) : 1;
  n = std::clamp(n, 1, o.spp - acc_->samples());
  trace(n);
  return true;
}

bool Session::idle() const {
  return !job_.valid() && world_ && !dirty_ && acc_ && acc_->options().width == width_ &&
         acc_->options().height == height_ && acc_->complete();
}

std::vector<std::uint8_t> Session::display_rgb() const {
  std::vector<std::uint8_t> out;
  display_rgb(out);
  return out;
}

void Session::display_rgb(std::vector<std::uint8_t>& out) const {
  const renderer::Framebuffer& fb = image_;
  out.resize(fb.pixels() * 3);
  const Vec3& bg = scene_.image.background;
  const float steps = float(srgb_.size() - 1);
  // By rows on the tracing threads: a 1280x720 frame on one core took about a tenth of a
  // moving frame's time in the window.
  tbb::task_arena arena(options_.threads > 0 ? options_.threads : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<int>(0, fb.height, 16), [&](const auto& rows) {
      for (std::size_t i = std::size_t(rows.begin()) * std::size_t(fb.width);
           i < std::size_t(rows.end()) * std::size_t(fb.width); ++i)
        for (std::size_t c = 0; c < 3; ++c) {
          const float over = fb.rgb[3 * i + c] + (1 - fb.alpha[i]) * float(bg[Eigen::Index(c)]);
          const float x = std::clamp(over, 0.f, 1.f);
          out[3 * i + c] = srgb_[std::size_t(std::lround(x * steps))];
        }
    });
  });
}

std::string Session::screenshot(const std::filesystem::path& path) {
  renderer::check_image_path(path);
  wait();
  if (!world_) fail("screenshot", "nothing is loaded");
  if (dirty_ || !acc_ || acc_->options().width != width_ || acc_->options().height != height_) {
    dirty_ = false;
    restart_frame(true);
  }
  if (!acc_->complete() || acc_->samples() == 0) trace(options_.spp - acc_->samples());
  writer_(path, image_, scene_.image.background);
  return render_command(path);
}

std::string Session::render_command(const std::filesystem::path& output) const {
  const renderer::CameraDesc& c = control_ ? control_->camera() : scene_.camera;
  std::ostringstream s;
  s << "quadrics render " << shell_word(options_.input.string()) << " -o "
    << shell_word(output.string()) << " --width " << width_ << " --height " << height_ << " --spp "
    << options_.spp << " --aov " << aov_name(aov_) << " --tracer "
    << to_string(world_ ? world_->tracer_kind : tracer_);
  if (c.eye) s << " --eye " << exact(*c.eye);
  if (c.look_at) s << " --look-at " << exact(*c.look_at);
  s << " --up " << exact(c.up) << " --fov " << exact(c.fov);
  const std::optional<double> shown = world_ ? world_->level : level();
  if (shown) s << " --error " << exact(*shown);
  s << " --ao " << ao_;
  if (options_.ao_distance) s << " --ao-distance " << exact(*options_.ao_distance);
  if (!shadows_) s << " --no-shadows";
  if (options_.ground) s << " --ground";
  if (!options_.blend) s << " --no-blend";
  if (options_.blend_margin != core::Blend::kMarginFraction)
    s << " --blend-margin " << exact(options_.blend_margin);
  s << " --seed " << options_.seed;
  return s.str();
}

std::string Session::title() const {
  std::ostringstream s;
  s << "quadrics view: " << options_.input.filename().string();
  if (!world_) {
    const LoadProgress p = progress();
    char buf[96];
    std::snprintf(buf, sizeof buf, " | loading: %s, %.1f s", p.stage.c_str(), p.seconds);
    return s.str() + buf;
  }
  char buf[160];
  std::snprintf(buf, sizeof buf, " | %.1f ms | %.1f Mrays/s | %d/%d spp", stats_.seconds * 1e3,
                stats_.mrays, stats_.samples, options_.spp);
  s << buf;
  if (stats_.width != width_) s << " at " << stats_.width << "x" << stats_.height;
  if (!levels_.empty()) {
    s << " | " << functions() << " functions, ";
    const std::optional<double> shown = world_->level;
    if (shown)
      s << "error " << *shown;
    else
      s << "finest";
  }
  s << " | " << aov_name(aov_) << " | " << to_string(world_->tracer_kind)
    << (shadows_ ? " | shadows" : " | no shadows") << (ao_ > 0 ? " | AO" : "");
  if (job_.valid()) s << " | loading...";
  s << " | h: help";
  return s.str();
}

std::filesystem::path Session::next_screenshot(const char* extension) const {
  for (int i = 1;; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "view_%04d%s", i, extension);
    if (!std::filesystem::exists(name)) return name;
  }
}

}  // namespace quadrics::viewer
