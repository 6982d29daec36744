#pragma once
// The integrator: stratified primary rays in 4x4 packets over 16x16 tiles (TBB), Lambert plus
// Blinn-Phong shading with hard shadows, optional ambient occlusion, and the AOVs.
#include <cstdint>
#include <string>
#include <vector>

#include "renderer/camera.hpp"
#include "renderer/framebuffer.hpp"
#include "renderer/tracer.hpp"
#include "renderer/world.hpp"

namespace quadrics::renderer {

// What the color channels show. kind and cells replace the albedo of quadric surfaces (the
// image stays shaded); normal and depth show the raw AOV.
enum class Aov { Color, Normal, Depth, Kind, Cells };
Aov parse_aov(const std::string& name);

struct Lighting {
  std::vector<LightDesc> lights;
  double ambient = 0.15;
  int ao_samples = 0;
  double ao_distance = 1;
};

// The scene's lights, or (when it has none) a key light from above, left and behind the
// camera, casting shadows, plus a weak shadowless fill from the right.
Lighting make_lighting(const SceneDesc& scene, const Camera& camera, const Box3& bounds);

struct RenderOptions {
  int width = 800, height = 600, spp = 4;
  Aov aov = Aov::Color;
  int threads = 0;  // 0 = all cores
  bool progress = true;
  std::uint64_t seed = 0;
};

struct RenderStats {
  std::uint64_t primary_rays = 0, shadow_rays = 0, ao_rays = 0;
  double seconds = 0;
  std::uint64_t rays() const { return primary_rays + shadow_rays + ao_rays; }
};

// Deterministic: every sample's random numbers depend only on (seed, pixel, sample), and every
// pixel is written by exactly one task, so any thread count gives the same image. Adds its rays
// and seconds to `stats`. Throws quadrics::Error if the size or spp is not positive.
// Throws quadrics::Error ("camera: ...") when the camera's eye, mapped into the world's render
// frame, lies beyond kRenderFrameLimit (about 1e18 scene diagonals from the scene): no float ray
// can start there. render() and render_samples() check it; callers may check it up front.
void check_camera_in_world(const World& world, const Camera& camera);

Framebuffer render(const World& world, const Tracer& tracer, const Camera& camera,
                   const Lighting& lighting, const RenderOptions& options, RenderStats& stats);

// A frame traced a few samples at a time (`quadrics view` refines its image while the camera
// rests). Sample s of pixel p is the same wherever it is traced: its random numbers hash (seed,
// p, s) and its stratum is s's among options.spp, and each pixel's sums take the samples in index
// order. So once samples [0, spp) are in, resolve() is bit for bit render()'s image with the same
// options, however the samples were split between calls.
// The side of the square tiles frames are traced in (TBB's unit of work), in pixels.
inline constexpr int kTileSize = 16;

class Accumulation {
 public:
  struct Pixel;  // one pixel's running sums (render.cpp)

  // The frame's size, spp (the samples it can take), aov, seed and threads. Throws
  // quadrics::Error if the size or spp is not positive.
  explicit Accumulation(const RenderOptions& options);
  ~Accumulation();
  Accumulation(Accumulation&&) noexcept;
  Accumulation& operator=(Accumulation&&) noexcept;

  // A new frame with `options` and no sample, in this one's memory (each tile's sums start
  // afresh at its first sample): the viewer's frames, 40 MB of sums at 1280x720, are not
  // allocated and cleared again at every move. Throws as the constructor does.
  void restart(const RenderOptions& options);

  const RenderOptions& options() const { return options_; }
  int samples() const { return samples_; }  // traced in every pixel so far, in [0, spp]
  bool complete() const { return samples_ >= options_.spp; }
  // The frame's tiles (16 x 16 pixels, row-major), and how many of them, from the first, hold
  // the next sample already (a pass traced in parts, render_pass_part; 0 when none is begun).
  int tiles() const;
  int pass_tiles() const { return pass_tiles_; }
  // The image of the samples so far, stored as render() stores its pixels (averaged over the
  // samples traced) with the AOV shown. Needs at least one sample.
  Framebuffer resolve() const;
  // The same into `fb`, whose memory is reused when it has the frame's size (the viewer's).
  void resolve(Framebuffer& fb) const;

 private:
  friend int render_samples(const World&, const Tracer&, const Camera&, const Lighting&, int,
                            Accumulation&, RenderStats&);
  friend int render_pass_part(const World&, const Tracer&, const Camera&, const Lighting&, int,
                              Accumulation&, RenderStats&);
  RenderOptions options_;
  int samples_ = 0;
  int pass_tiles_ = 0;
  std::vector<Pixel> sums_;  // tile by tile, 16 x 16 pixels each, row-major within a tile
};

// Traces the frame's next `count` samples (fewer once spp are in) and adds them to `acc`, with the
// same world, tracer, camera and lighting on every call. Returns the samples added; adds its rays
// and seconds to `stats`.
int render_samples(const World& world, const Tracer& tracer, const Camera& camera,
                   const Lighting& lighting, int count, Accumulation& acc, RenderStats& stats);

// The next sample of the next `tile_count` tiles of the frame (fewer at its end): one pass
// traced in parts, so that a caller on a time budget (the viewer, at a large frame's first
// sample) answers between them. Once the last tile has it, acc.samples() grows by one;
// render_samples finishes a pass begun here first. Each pixel's samples are summed in index
// order as render_samples sums them, so the frame stays render()'s bit for bit. Returns the
// tiles traced (0 when the frame is complete).
int render_pass_part(const World& world, const Tracer& tracer, const Camera& camera,
                     const Lighting& lighting, int tile_count, Accumulation& acc,
                     RenderStats& stats);

// Color of a leaf index for the `cells` AOV, and of a cell kind for `kind` (linear RGB).
Vec3 cell_color(std::uint32_t index);
Vec3 kind_color(core::CellKind kind);

}  // namespace quadrics::renderer
