// quadrics view: the interactive progressive viewer (viewer/), or with --script a replay of
// camera moves and keys, in a window (--window) or offscreen. Runs in the quadrics-render
// helper: screenshots are image files (image_io, OpenImageIO).
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>

#include "commands.hpp"
#include "image_io/image_io.hpp"
#include "renderer/render.hpp"
#include "util/error.hpp"
#include "viewer/script.hpp"
#include "viewer/session.hpp"
#include "viewer/window.hpp"

namespace quadrics::cli {

namespace {

struct ViewArgs {
  std::string input, tracer = "embree", aov = "color", script;
  std::optional<int> width, height, ao;
  int spp = 16, threads = 0;
  std::optional<double> error, fov, ao_distance;
  std::vector<double> eye, look_at, up;
  std::uint64_t seed = 0;
  bool ground = false, no_blend = false, no_shadows = false, window = false, stats = false;
  double blend_margin = core::Blend::kMarginFraction;
  double budget_ms = 50;
};

std::optional<Vec3> vec3_of(const std::vector<double>& v) {
  if (v.empty()) return std::nullopt;
  return Vec3(v[0], v[1], v[2]);
}

// Seconds since this process was started (`quadrics view` execs the helper in the same
// process, so since `quadrics` was launched), from /proc; 0 when it cannot be read.
double process_age() {
  std::ifstream stat("/proc/self/stat"), uptime("/proc/uptime");
  std::string text;
  std::getline(stat, text);
  double up = 0;
  uptime >> up;
  const auto paren = text.rfind(')');
  if (paren == std::string::npos || !(up > 0)) return 0;
  std::istringstream fields(text.substr(paren + 2));
  std::string field;
  // Field 22 (starttime, clock ticks after boot); fields after the name start at 3.
  for (int i = 3; i <= 22 && fields >> field; ++i) {
  }
  const double ticks = std::strtod(field.c_str(), nullptr);
  const long hz = ::sysconf(_SC_CLK_TCK);
  return hz > 0 && ticks > 0 ? std::max(0.0, up - ticks / double(hz)) : 0;
}

void run(const ViewArgs& a) {
  if (a.window && a.script.empty()) fail("--window", "only with --script (a view opens one)");
  std::optional<viewer::Script> script;
  if (!a.script.empty()) script = viewer::load_script(a.script);
  viewer::ViewOptions o;
  o.input = a.input;
  o.width = a.width, o.height = a.height;
  o.spp = a.spp;
  o.threads = a.threads;
  o.error = a.error;
  o.tracer = a.tracer == "kdtree" ? viewer::TracerKind::KdTree : viewer::TracerKind::Embree;
  o.aov = renderer::parse_aov(a.aov);
  o.ao = a.ao;
  o.ao_distance = a.ao_distance;
  o.shadows = !a.no_shadows;
  o.ground = a.ground;
  o.blend = !a.no_blend;
  o.blend_margin = a.blend_margin;
  o.seed = a.seed;
  o.eye = vec3_of(a.eye), o.look_at = vec3_of(a.look_at), o.up = vec3_of(a.up);
  o.fov = a.fov;
  o.frame_budget = a.budget_ms * 1e-3;
  // The window first: without a display this fails before any loading.
  std::optional<viewer::Window> window;
  if (!script || a.window)
    window.emplace(a.width.value_or(1280), a.height.value_or(720), "quadrics view: " + a.input);
  const double age = a.stats ? process_age() : 0;
  viewer::Session session(
      o, [](const std::filesystem::path& path, const renderer::Framebuffer& fb,
            const Vec3& background) { image_io::write_image(path, fb, background); });
  if (window)
    window->run(session, std::move(script));
  else
    viewer::run_headless(session, std::move(*script));
  if (a.stats && session.first_image_seconds())
    std::printf(
        "view: first image %.3f s after launch, %.3f s after the session started (the last "
        "load: models and cuts %.3f s, tracer %.3f s; %zu functions)\n",
        age + *session.first_image_seconds(), *session.first_image_seconds(),
        session.world_seconds(), session.tracer_seconds(), session.functions());
}

}  // namespace

void add_view_command(CLI::App& app) {
  auto args = std::make_shared<ViewArgs>();
  CLI::App* cmd = app.add_subcommand(
      "view", "Interactive progressive viewer of a model (.qsm), a mesh or a scene (.json)");
  cmd->add_option("input", args->input, "Scene file, .qsm model or triangle mesh")->required();
  cmd->add_option("--width", args->width, "View width in pixels (default 1280)")
      ->check(CLI::Range(1, 32768));
  cmd->add_option("--height", args->height, "View height in pixels (default 720)")
      ->check(CLI::Range(1, 32768));
  cmd->add_option("--spp", args->spp,
                  "Samples per pixel a resting view gathers (screenshots have them all)")
      ->capture_default_str()
      ->check(CLI::Range(1, 4096));
  cmd->add_option("--threads", args->threads, "Worker threads (0 = all cores)")
      ->check(thread_count());
  cmd->add_option("--tracer", args->tracer,
                  "embree (default) or kdtree (reference: quadrics and planes only)")
      ->check(CLI::IsMember({"embree", "kdtree"}));
  cmd->add_option("--aov", args->aov, "First view: color, normal, depth, kind or cells")
      ->check(CLI::IsMember({"color", "normal", "depth", "kind", "cells"}));
  cmd->add_option("--error", args->error,
                  "First error level for quadrics objects that set none (fraction of the "
                  "diagonal; [ and ] step through the stored levels)")
      ->check(
          finite_number_where("a fraction in [0, 1]", [](double v) { return v >= 0 && v <= 1; }));
  add_camera_options(cmd, args->eye, args->look_at, args->up, args->fov);
  cmd->add_option("--ao", args->ao,
                  "Ambient occlusion samples per hit (0 = off; the a key turns 8 on)")
      ->check(CLI::Range(0, 1024));
  cmd->add_option("--ao-distance", args->ao_distance,
                  "Ambient occlusion ray length (default 0.2 x diagonal)")
      ->check(positive_number());
  cmd->add_option("--seed", args->seed, "Sampling seed");
  cmd->add_flag("--ground", args->ground, "Add a ground plane under the objects");
  cmd->add_flag("--no-shadows", args->no_shadows, "Start with shadows off (the s key)");
  cmd->add_flag("--no-blend", args->no_blend,
                "Trace each cell's quadric clipped to its box instead of the blended surface");
  cmd->add_option("--blend-margin", args->blend_margin,
                  "Width of the bands where neighbouring cells blend, in (0, 0.5)")
      ->capture_default_str()
      ->check(blend_margin_fraction());
  cmd->add_option("--budget-ms", args->budget_ms,
                  "Time a frame may take while the view moves; slower frames are traced at a "
                  "fraction of the size")
      ->capture_default_str()
      ->check(positive_number());
  cmd->add_option("--script", args->script,
                  "Replay camera moves and keys from FILE (README: Viewer), write its screenshots "
                  "and exit; offscreen unless --window")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--window", args->window, "Replay the --script in a window");
  cmd->add_flag("--stats", args->stats,
                "At exit, print when the first image came and what loading took");
  cmd->callback([args] { run(*args); });
}

}  // namespace quadrics::cli
