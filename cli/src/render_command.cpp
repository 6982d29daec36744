// quadrics render: scenes, models and meshes to PNG/JPEG/EXR (see renderer/). Runs in the
// quadrics-render helper (helper_command.cpp says why).
#include <tbb/info.h>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>

#include "commands.hpp"
#include "image_io/image_io.hpp"
#include "renderer/embree_tracer.hpp"
#include "renderer/kdtree_scene_tracer.hpp"
#include "renderer/render.hpp"
#include "util/error.hpp"
#include "util/memory.hpp"
#include "util/progress.hpp"

namespace quadrics::cli {

namespace {

// The command line. Options that a scene file also sets are optional: given, they override the
// scene; absent, the scene's value (or its default) stands.
struct RenderArgs {
  std::string input, output, tracer = "embree", aov = "color", frame;
  std::optional<int> width, height, spp, ao;
  std::optional<double> error, fov, ao_distance;
  std::vector<double> eye, look_at, up;
  int threads = 0, packet = 16, orbit = 0;
  std::uint64_t seed = 0;
  bool stats = false, quiet = false, ground = false, no_blend = false, no_shadows = false;
  double blend_margin = core::Blend::kMarginFraction;
};

Vec3 vec3_of(const std::vector<double>& v) { return {v[0], v[1], v[2]}; }

// OUT itself for a single frame, OUT_0000.ext ... for an orbit.
std::filesystem::path frame_path(const std::filesystem::path& out, int frame, int frames) {
  if (frames <= 1) return out;
  char num[16];
  std::snprintf(num, sizeof num, "_%04d", frame);
  return out.parent_path() / (out.stem().string() + num + out.extension().string());
}

std::unique_ptr<renderer::Tracer> make_tracer(const RenderArgs& a, const renderer::World& world) {
  if (a.tracer == "embree")
    return std::make_unique<renderer::EmbreeTracer>(world, a.packet, a.threads);
  if (a.tracer == "kdtree") return std::make_unique<renderer::KdTreeSceneTracer>(world);
  fail("--tracer", "expected embree or kdtree, got '" + a.tracer + "'");
}

// --stats: what was traced and how fast, and the memory per owner (Embree's BVHs, the plugin's
// per-cell arrays, the scene's shared cells and meshes), each counted once.
void print_stats(const RenderArgs& a, const renderer::RenderOptions& opt,
                 const renderer::Tracer& tracer, const renderer::World& world,
                 const renderer::RenderStats& s, double load_seconds) {
  const int threads = a.threads > 0 ? a.threads : tbb::info::default_concurrency();
  std::printf("render: %dx%d, %d spp, %s, %d threads\n", opt.width, opt.height, opt.spp,
              tracer.name().c_str(), threads);
  std::printf("rays: %.3fM (%.3fM primary, %.3fM shadow, %.3fM AO) in %.3f s: %.2f Mrays/s\n",
              s.rays() * 1e-6, s.primary_rays * 1e-6, s.shadow_rays * 1e-6, s.ao_rays * 1e-6,
              s.seconds, s.seconds > 0 ? s.rays() * 1e-6 / s.seconds : 0.0);
  const double mb = 1.0 / 1048576.0;
  const std::size_t total = tracer.accel_bytes() + tracer.geometry_bytes() + world.geometry_bytes;
  std::printf(
      "load: %.3f s; BVH build: %.3f s; geometry memory: %.2f MB (acceleration %.2f MB, "
      "plugin surface boxes %.2f MB, shared cells and meshes %.2f MB); peak RSS %.1f MB\n",
      load_seconds, tracer.build_seconds(), double(total) * mb, double(tracer.accel_bytes()) * mb,
      double(tracer.geometry_bytes()) * mb, double(world.geometry_bytes) * mb,
      double(util::peak_memory_bytes()) * mb);
}

// The input as a scene, with the command line's overrides applied and checked.
renderer::SceneDesc scene_with_overrides(const RenderArgs& a) {
  renderer::SceneDesc scene = renderer::scene_for_input(a.input);
  if (a.width) scene.image.width = *a.width;
  if (a.height) scene.image.height = *a.height;
  if (a.spp) scene.image.spp = *a.spp;
  if (a.ao) scene.ao.samples = *a.ao;
  if (a.ao_distance) scene.ao.distance = *a.ao_distance;
  if (!a.eye.empty()) scene.camera.eye = vec3_of(a.eye);
  if (!a.look_at.empty()) scene.camera.look_at = vec3_of(a.look_at);
  if (!a.up.empty()) scene.camera.up = vec3_of(a.up);
  if (a.fov) scene.camera.fov = *a.fov;
  if (a.orbit < 0) fail("--orbit", "expected a frame count >= 1");
  if (!(scene.camera.up.norm() > 0)) fail("--up", "expected a non-zero vector");
  return scene;
}

// Where the camera came from, for its errors: the options that set it, else the input (a
// scene file's "camera").
std::string camera_source(const RenderArgs& a) {
  std::string options;
  const auto add = [&](bool given, const char* name) {
    if (given) options += (options.empty() ? "" : ", ") + std::string(name);
  };
  add(!a.eye.empty(), "--eye");
  add(!a.look_at.empty(), "--look-at");
  add(!a.up.empty(), "--up");
  add(a.fov.has_value(), "--fov");
  return options.empty() ? a.input : options;
}

// A degenerate view (eye on look_at, up along the view, values beyond double range, an eye
// beyond what the world's float rays reach) is refused once, before any frame, naming its source.
void check_camera(const RenderArgs& a, const renderer::World& world,
                  const renderer::CameraDesc& desc, int width, int height) {
  try {
    const renderer::Camera camera(desc, width, height);
    renderer::check_camera_in_world(world, camera);
  } catch (const quadrics::Error& e) {
    fail(camera_source(a), e.what());
  }
}

// The output path is checked first, so a typo costs no loading. The world and the tracer are
// built once for all orbit frames; "load" time in --stats includes the tracer's BVH build.
// --frame frames the default camera on another file's bounds, so a model and its ground-truth
// mesh render the same view.
void run(const RenderArgs& a) {
  const auto t0 = std::chrono::steady_clock::now();
  renderer::check_image_path(a.output);
  const renderer::SceneDesc scene = scene_with_overrides(a);
  renderer::WorldOptions wo;
  wo.default_error = a.error;
  wo.ground = a.ground;
  wo.blend = !a.no_blend;
  wo.blend_margin = a.blend_margin;
  wo.up = scene.camera.up;
  const renderer::World world = load_world(scene, wo);
  for (const renderer::Prototype& p : world.prototypes)
    if (p.model)
      warn_if_no_surface(
          *p.model, p.error.value_or(p.model->options.error),
          p.path.empty() || p.path == world.name ? world.name : world.name + ": " + p.path);
  const Box3 framing = a.frame.empty() ? world.bounds : renderer::file_bounds(a.frame, a.error);
  const double aspect = double(scene.image.width) / scene.image.height;
  const renderer::CameraDesc base = frame_bounds(scene.camera, framing, aspect);
  check_camera(a, world, base, scene.image.width, scene.image.height);
  const std::unique_ptr<renderer::Tracer> tracer = make_tracer(a, world);
  const double load_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  renderer::RenderOptions opt;
  opt.width = scene.image.width, opt.height = scene.image.height, opt.spp = scene.image.spp;
  opt.aov = renderer::parse_aov(a.aov);
  opt.threads = a.threads;
  opt.progress = !a.quiet;
  opt.seed = a.seed;
  renderer::RenderStats stats;
  const int frames = std::max(a.orbit, 1);
  for (int f = 0; f < frames; ++f) {
    const renderer::CameraDesc desc = a.orbit > 0 ? orbit(base, 360.0 * f / frames) : base;
    const renderer::Camera camera(desc, opt.width, opt.height);
    renderer::Lighting lighting = make_lighting(scene, camera, world.bounds);
    if (a.no_shadows)
      for (renderer::LightDesc& light : lighting.lights) light.shadows = false;
    const renderer::Framebuffer fb = render(world, *tracer, camera, lighting, opt, stats);
    const auto path = frame_path(a.output, f, frames);
    image_io::write_image(path, fb, scene.image.background);
    if (!a.quiet) std::cerr << "render: wrote " << path.string() << "\n";
  }
  if (a.stats) print_stats(a, opt, *tracer, world, stats, load_seconds);
}

}  // namespace

void add_render_command(CLI::App& app) {
  auto args = std::make_shared<RenderArgs>();
  CLI::App* cmd = app.add_subcommand(
      "render", "Ray trace a scene (.json), a model (.qsm) or a mesh (.off/.ply/.obj)");
  cmd->add_option("input", args->input, "Scene file, .qsm model or triangle mesh")->required();
  cmd->add_option("-o,--output", args->output, "Output image: .png, .jpg or .exr (all AOVs)")
      ->required();
  cmd->add_option("--width", args->width, "Image width (overrides the scene)")
      ->check(CLI::Range(1, 32768));
  cmd->add_option("--height", args->height, "Image height (overrides the scene)")
      ->check(CLI::Range(1, 32768));
  cmd->add_option("--spp", args->spp, "Samples per pixel, stratified (default 4)")
      ->check(CLI::Range(1, 4096));
  cmd->add_option("--threads", args->threads, "Worker threads (0 = all cores)")
      ->check(thread_count());
  cmd->add_option("--tracer", args->tracer,
                  "embree (default) or kdtree (reference: quadrics and planes only)")
      ->check(CLI::IsMember({"embree", "kdtree"}));
  cmd->add_option("--packet", args->packet,
                  "Primary/shadow ray packet width for Embree: 1, 4, 8 or 16")
      ->check(CLI::IsMember({1, 4, 8, 16}));
  cmd->add_option("--aov", args->aov, "Color channels show: color, normal, depth, kind or cells")
      ->check(CLI::IsMember({"color", "normal", "depth", "kind", "cells"}));
  cmd->add_option("--error", args->error,
                  "Error level for quadrics objects that set none (fraction of the diagonal)")
      ->check(
          finite_number_where("a fraction in [0, 1]", [](double v) { return v >= 0 && v <= 1; }));
  add_camera_options(cmd, args->eye, args->look_at, args->up, args->fov);
  cmd->add_option("--frame", args->frame,
                  "Frame the default camera on this file's bounds (e.g. the ground-truth mesh)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--orbit", args->orbit, "Render N frames around the up axis to OUT_0000.ext ...")
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--ao", args->ao, "Ambient occlusion samples per hit (0 = off)")
      ->check(CLI::Range(0, 1024));
  cmd->add_option("--ao-distance", args->ao_distance,
                  "Ambient occlusion ray length (default 0.2 x diagonal)")
      ->check(positive_number());
  cmd->add_option("--seed", args->seed, "Sampling seed");
  cmd->add_flag("--ground", args->ground, "Add a ground plane under the objects");
  cmd->add_flag("--no-shadows", args->no_shadows, "No light casts shadows (no shadow rays)");
  cmd->add_flag("--no-blend", args->no_blend,
                "Trace each cell's quadric clipped to its box (the thesis's surface, with cracks "
                "between cells) instead of the continuous blended surface");
  cmd->add_option("--blend-margin", args->blend_margin,
                  "Width of the bands where neighbouring cells blend, as a fraction of the cells' "
                  "extents, in (0, 0.5): wider is smoother, narrower traces faster")
      ->capture_default_str()
      ->check(blend_margin_fraction());
  cmd->add_flag("--stats", args->stats,
                "Print rays traced, Mrays/s, BVH build time and geometry memory");
  cmd->add_flag("-q,--quiet", args->quiet, "No progress bar or messages");
  cmd->callback([args] { run(*args); });
}

}  // namespace quadrics::cli
