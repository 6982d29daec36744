// The integrator. The image is cut into 16x16-pixel tiles, TBB's unit of work, and a tile into
// 4x4-pixel blocks: each block and sample is one 16-ray packet. 16 lanes is the widest Embree
// packet (rtcIntersect16); a square block keeps the rays' directions close, so they visit the
// same BVH nodes and cells, more than a 16x1 row would. A tile (16 packets per sample) is enough
// work to amortize a task, and there are enough tiles (1900 at 800x600) for any thread count to
// balance. A tile's sums live on the task's stack, and every pixel belongs to exactly one tile,
// so no two threads write the same pixel.
//
// Each hit is shaded with ambient light (times ambient occlusion), then per light a packet of
// shadow rays and Lambert + Blinn-Phong. All in linear RGB, floats.
//
// Rays are traced in the render frame (World::render_from_world, render_frame.hpp), where the
// scene's diagonal is about 1: the camera's eye, point lights and the AO distance are mapped there
// in double before anything becomes a float, and the depth channel and a point light's falloff
// are measured back in world units. So the same scene at any scale gives the same image.
#include "renderer/render.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>

#include "renderer/sampling.hpp"
#include "util/error.hpp"
#include "util/progress.hpp"

namespace quadrics::renderer {

Aov parse_aov(const std::string& name) {
  if (name == "color") return Aov::Color;
  if (name == "normal") return Aov::Normal;
  if (name == "depth") return Aov::Depth;
  if (name == "kind") return Aov::Kind;
  if (name == "cells") return Aov::Cells;
  fail("--aov", "expected color, normal, depth, kind or cells, got '" + name + "'");
}

// A hash of the index, not a palette: neighbouring cells, often close in index, get unrelated
// colors, and a cell keeps its color in every render of the same cut.
Vec3 cell_color(std::uint32_t index) {
  const std::uint64_t h = hash64(0x5eed, index);
  // Bright, saturated-ish colors: each channel in [0.15, 0.95].
  return {0.15 + 0.8 * uniform01(h), 0.15 + 0.8 * uniform01(mix64(h)),
          0.15 + 0.8 * uniform01(mix64(h + 1))};
}

Vec3 kind_color(core::CellKind kind) {
  switch (kind) {
    case core::CellKind::Bivariate:
      return {0.20, 0.45, 0.85};  // blue, as height fields
    case core::CellKind::General:
      return {0.85, 0.30, 0.20};  // red, as general quadrics
    case core::CellKind::Filler:
      return {0.30, 0.75, 0.30};  // green: the blend closing the surface at an empty cell
    case core::CellKind::Edge:
      return {0.95, 0.80, 0.15};  // yellow: two sheets meeting at a crease
    case core::CellKind::Corner:
      return {0.75, 0.30, 0.85};  // purple: three or four sheets meeting at a corner
    case core::CellKind::Empty:
      break;
  }
  return {0.5, 0.5, 0.5};
}

Lighting make_lighting(const SceneDesc& scene, const Camera& camera, const Box3& bounds) {
  Lighting l;
  l.ambient = scene.ambient;
  l.ao_samples = scene.ao.samples;
  const double diag = bounds.is_empty() ? 1.0 : bounds.size().stableNorm();
  l.ao_distance = scene.ao.distance ? *scene.ao.distance : 0.2 * diag;
  l.lights = scene.lights;
  if (l.lights.empty()) {
    LightDesc key;
    key.direction =
        -(-0.5 * camera.forward() + 1.0 * camera.up() - 0.6 * camera.right()).normalized();
    key.intensity = 0.9;
    LightDesc fill;
    fill.direction =
        -(-0.3 * camera.forward() + 0.2 * camera.up() + 1.0 * camera.right()).normalized();
    fill.intensity = 0.25;
    fill.shadows = false;
    l.lights = {key, fill};
  }
  return l;
}

// One pixel's samples, summed while its tile is traced (render) or across calls
// (render_samples). Color and coverage are averaged over all samples (premultiplied by
// coverage), depth over the samples that hit, and the normal is the normalized sum. cell and
// kind are labels, which do not average: they come from the hitting sample nearest the pixel's
// center.
struct Accumulation::Pixel {
  Eigen::Vector3f color = Eigen::Vector3f::Zero();
  Eigen::Vector3f normal = Eigen::Vector3f::Zero();
  float depth = 0;
  int hits = 0;
  float center_distance = std::numeric_limits<float>::infinity();
  float cell = -1, kind = 0;
};

namespace {

using V3f = Eigen::Vector3f;
constexpr int kTile = kTileSize;
constexpr int kBlock = 4;  // a packet covers 4x4 pixels
static_assert(kBlock * kBlock == kLanes && kTile % kBlock == 0);

// Accumulation::Pixel (above) says what is summed and how it is averaged.
using PixelSum = Accumulation::Pixel;

struct RayCounts {
  std::uint64_t primary = 0, shadow = 0, ao = 0;
};

// The surface point a primary lane hit, ready for shading. Both normals face the viewer: hits
// report the quadric's gradient unflipped and meshes are seen from either side.
struct ShadePoint {
  V3f p, ng, ns, view;  // ng geometric, ns shading (interpolated or blended), view toward the eye
  V3f albedo;           // the material's, or the kind/cells AOV's color
  const MaterialDesc* material;
  float cell, kind;  // the EXR's cell and kind channels
};

// A light seen from a shading point: unit direction toward it, distance (infinite for a
// directional light) and the irradiance it brings, 0 when it is behind the shading normal.
struct LightSample {
  V3f to_light = V3f::Zero();
  float distance = std::numeric_limits<float>::infinity();
  float irradiance = 0;
};

// The primary rays of one packet and what each lane's sample carries on into shading.
struct PrimaryPacket {
  WorldRayPacket rays;
  std::array<SampleRng, kLanes> rngs;           // the lane's (seed, pixel, sample) stream
  std::array<float, kLanes> center_distance{};  // squared, sample to its pixel's center, pixels
};

// Cosine-weighted direction about unit n for uniforms u1, u2 (Malley: a uniform point on the
// unit disk lifted to the hemisphere), in the orthonormal basis of Duff et al. 2017.
V3f cosine_direction(const V3f& n, float u1, float u2) {
  const float sign = std::copysign(1.f, n.z());
  const float a = -1.f / (sign + n.z()), b = n.x() * n.y() * a;
  const V3f t(1 + sign * n.x() * n.x() * a, sign * b, -sign * n.x());
  const V3f bt(b, sign + n.y() * n.y() * a, -n.y());
  const float rad = std::sqrt(u1), phi = 2 * float(M_PI) * u2;
  return t * (rad * std::cos(phi)) + bt * (rad * std::sin(phi)) +
         n * std::sqrt(std::max(0.f, 1 - u1));
}

// Pixel i of fb from its sums over `samples` samples (PixelSum says what is averaged over
// what).
void store(const PixelSum& s, int samples, std::size_t i, Framebuffer& fb) {
  const float inv = 1.f / float(samples);
  if (s.hits == 0) fb.set_empty(i);  // fb may be a reused one
  for (int c = 0; c < 3; ++c) fb.rgb[3 * i + std::size_t(c)] = s.color[c] * inv;
  fb.alpha[i] = float(s.hits) * inv;
  if (s.hits == 0) return;
  const V3f n = s.normal.norm() > 0 ? V3f(s.normal.normalized()) : V3f::Zero();
  for (int c = 0; c < 3; ++c) fb.normal[3 * i + std::size_t(c)] = n[c];
  fb.depth[i] = s.depth / float(s.hits);
  fb.cell[i] = s.cell;
  fb.kind[i] = s.kind;
}

// The tile's sums over `samples` samples into fb (pixels past the image's edges are dropped).
void store_tile(const RenderOptions& opt, int tx, int ty, const PixelSum* sums, int samples,
                Framebuffer& fb) {
  const int x0 = tx * kTile, y0 = ty * kTile;
  for (int ly = 0; ly < kTile; ++ly)
    for (int lx = 0; lx < kTile; ++lx) {
      const int x = x0 + lx, y = y0 + ly;
      if (x >= opt.width || y >= opt.height) continue;
      store(sums[ly * kTile + lx], samples,
            std::size_t(y) * std::size_t(opt.width) + std::size_t(x), fb);
    }
}

}  // namespace

void check_camera_in_world(const World& world, const Camera& camera) {
  const Vec3 eye = world.render_from_world.point(camera.eye());
  if (!(eye.cwiseAbs().maxCoeff() < kRenderFrameLimit))
    fail("camera",
         "the eye lies too far from the scene (more than 1e18 of its diagonals): no "
         "float ray can start there");
}

namespace {

// Traces and shades tiles; immutable, shared by every task. eps_ offsets shadow and AO rays from
// their surface point along ng (1e-4 of the scene's diagonal, in the render frame): far above the
// float rounding of the hit point, so a ray does not find its own surface, and far below any
// visible detail.
class Integrator {
 public:
  Integrator(const World& w, const Tracer& t, const Camera& c, const Lighting& l,
             const RenderOptions& o)
      : world_(w),
        tracer_(t),
        lighting_(l),
        opt_(o),
        strata_(strata(o.spp)),
        camera_(c),
        world_from_render_(w.render_from_world.inverse()),
        eye_(w.render_from_world.point(c.eye()).cast<float>()),
        ao_distance_(float(w.render_from_world.length(l.ao_distance))) {
    check_camera_in_world(w, c);
    const double diag = w.bounds.is_empty() ? 1.0 : w.bounds.size().stableNorm();
    eps_ = float(1e-4 * w.render_from_world.length(diag));
    for (const LightDesc& light : l.lights) {
      lights_.push_back(light);
      lights_.back().position = w.render_from_world.point(light.position);
    }
  }

  // Samples [s0, s1) of every 4x4 block of tile (tx, ty), added to the tile's sums (kTile x
  // kTile, row-major); pixels past the image's right and bottom edges are traced as invalid
  // lanes. Each pixel's sums take its samples in index order.
  void trace(int tx, int ty, int s0, int s1, PixelSum* sums, RayCounts& counts) const {
    const int x0 = tx * kTile, y0 = ty * kTile;
    for (int s = s0; s < s1; ++s)
      for (int by = 0; by < kTile; by += kBlock)
        for (int bx = 0; bx < kTile; bx += kBlock)
          packet(x0 + bx, y0 + by, s, x0, y0, sums, counts);
  }

  // Tile (tx, ty): every sample of every 4x4 block, then the sums into fb.
  void tile(int tx, int ty, Framebuffer& fb, RayCounts& counts) const {
    PixelSum sums[kTile * kTile];
    trace(tx, ty, 0, opt_.spp, sums, counts);
    store_tile(opt_, tx, ty, sums, opt_.spp, fb);
  }

 private:
  // Sub-pixel position of sample s: the center for one sample, else jittered in its stratum.
  std::pair<float, float> subpixel(SampleRng& rng, int s) const {
    if (opt_.spp == 1) return {0.5f, 0.5f};
    const auto [nx, ny] = strata_;
    const float jx = rng.next(), jy = rng.next();
    return {(float(s % nx) + jx) / float(nx), (float(s / nx) + jy) / float(ny)};
  }

  // Sample s of the 4x4 block whose top-left pixel is (bx, by), in the tile at (x0, y0): one
  // primary ray per pixel, traced, shaded and added to the tile's sums.
  void packet(int bx, int by, int s, int x0, int y0, PixelSum* sums, RayCounts& counts) const {
    PrimaryPacket primary;
    if (!primary_rays(bx, by, s, primary, counts)) return;
    const WorldRayPacket& rays = primary.rays;
    WorldHitPacket hits;
    tracer_.intersect(rays, hits);
    std::array<ShadePoint, kLanes> pts;
    std::array<bool, kLanes> lit{};
    for (int i = 0; i < kLanes; ++i) {
      const auto l = std::size_t(i);
      lit[l] = rays.valid[l] && hits.hit[l];
      if (lit[l]) pts[l] = shade_point(rays, hits, i);
    }
    std::array<V3f, kLanes> color;
    shade(pts, lit, primary.rngs, color, counts);
    for (int i = 0; i < kLanes; ++i) {
      const auto l = std::size_t(i);
      if (!lit[l]) continue;
      PixelSum& px = sums[(by - y0 + i / kBlock) * kTile + (bx - x0 + i % kBlock)];
      px.color += color[l];
      px.normal += pts[l].ns;
      // In world units: the render frame's scale is a power of two, so this is exact.
      px.depth += float(world_from_render_.length(hits.t[l]));
      ++px.hits;
      if (primary.center_distance[l] < px.center_distance) {
        px.center_distance = primary.center_distance[l];
        px.cell = pts[l].cell, px.kind = pts[l].kind;
      }
    }
  }

  // The block's primary rays for sample s (lane i = pixel (bx + i % 4, by + i / 4)), coherent:
  // they all leave the eye. Each lane's random stream hashes (seed, pixel, sample), so a sample
  // draws the same numbers whichever thread traces it and in whatever order; the stream then
  // goes on into the sample's AO rays. Returns false when the block is wholly off the image.
  bool primary_rays(int bx, int by, int s, PrimaryPacket& primary, RayCounts& counts) const {
    WorldRayPacket& rays = primary.rays;
    rays.coherent = true;
    bool any = false;
    for (int i = 0; i < kLanes; ++i) {
      const auto l = std::size_t(i);
      const int x = bx + i % kBlock, y = by + i / kBlock;
      rays.valid[l] = x < opt_.width && y < opt_.height;
      if (!rays.valid[l]) continue;
      any = true;
      SampleRng& rng = primary.rngs[l];
      rng = SampleRng(opt_.seed, std::uint64_t(y) * std::uint64_t(opt_.width) + std::uint64_t(x),
                      std::uint64_t(s));
      const auto [sx, sy] = subpixel(rng, s);
      primary.center_distance[l] = (sx - 0.5f) * (sx - 0.5f) + (sy - 0.5f) * (sy - 0.5f);
      const V3f d = camera_.direction(x + sx, y + sy).cast<float>();
      rays.ox[l] = eye_.x(), rays.oy[l] = eye_.y(), rays.oz[l] = eye_.z();
      rays.dx[l] = d.x(), rays.dy[l] = d.y(), rays.dz[l] = d.z();
      rays.tnear[l] = 0, rays.tfar[l] = std::numeric_limits<float>::infinity();
      ++counts.primary;
    }
    return any;
  }

  // A smooth mesh's shading normal on triangle `prim` at barycentric (u, v): its vertex normals
  // interpolated, in world space (a baked mesh's normals already are), on the side of ng; ng
  // itself where the interpolation cancels.
  static V3f mesh_normal(const Prototype& p, const Surface& s, std::uint32_t prim, float u, float v,
                         const V3f& ng) {
    const auto& t = p.mesh.triangles[prim];
    auto n = [&](int k) {
      const auto& a = p.mesh.normals[t[std::size_t(k)]];
      return Eigen::Vector3d(a[0], a[1], a[2]);
    };
    Eigen::Vector3d ns = (1 - u - v) * n(0) + u * n(1) + v * n(2);
    if (!p.baked) ns = s.normal_to_world * ns;
    if (!(ns.norm() > 0)) return ng;
    const V3f unit = ns.normalized().cast<float>();
    return unit.dot(ng) < 0 ? V3f(-unit) : unit;
  }

  // Lane i's hit as a ShadePoint: position, normals turned toward the viewer, material, and
  // for quadrics the cell's index and kind (the cell and kind channels, and those AOVs' colors).
  ShadePoint shade_point(const WorldRayPacket& r, const WorldHitPacket& h, int i) const {
    const auto l = std::size_t(i);
    ShadePoint sp;
    const V3f d(r.dx[l], r.dy[l], r.dz[l]);
    sp.p = V3f(r.ox[l], r.oy[l], r.oz[l]) + h.t[l] * d;
    sp.view = -d;
    sp.ng = V3f(h.nx[l], h.ny[l], h.nz[l]);
    if (sp.ng.dot(d) > 0) sp.ng = -sp.ng;
    const Surface& s = world_.surfaces[h.surface[l]];
    const Prototype& p = world_.prototypes[s.prototype];
    sp.material = &s.material;
    sp.ns = sp.ng;
    sp.cell = -1, sp.kind = 0;
    sp.albedo = s.material.color.cast<float>();
    if (p.type == ShapeType::Mesh && !p.mesh.normals.empty() && h.prim[l] < p.mesh.triangles.size())
      sp.ns = mesh_normal(p, s, h.prim[l], h.u[l], h.v[l], sp.ng);
    if (p.type == ShapeType::Quadrics && h.prim[l] < p.cells->size()) {
      const core::CellKind k = (*p.cells)[h.prim[l]].surface.kind;
      sp.cell = float(h.prim[l]);
      sp.kind = float(static_cast<std::uint32_t>(k));
      if (opt_.aov == Aov::Kind) sp.albedo = kind_color(k).cast<float>();
      if (opt_.aov == Aov::Cells) sp.albedo = cell_color(h.prim[l]).cast<float>();
    }
    return sp;
  }

  void set_ray(WorldRayPacket& r, std::size_t l, const V3f& o, const V3f& d, float tfar) const {
    r.valid[l] = true;
    r.ox[l] = o.x(), r.oy[l] = o.y(), r.oz[l] = o.z();
    r.dx[l] = d.x(), r.dy[l] = d.y(), r.dz[l] = d.z();
    r.tnear[l] = 0, r.tfar[l] = tfar;
  }

  // The color of each lit lane: ambient (scaled by the lane's AO) plus every light's share.
  void shade(const std::array<ShadePoint, kLanes>& pts, const std::array<bool, kLanes>& lit,
             std::array<SampleRng, kLanes>& rngs, std::array<V3f, kLanes>& color,
             RayCounts& counts) const {
    std::array<float, kLanes> ao;
    ao.fill(1.f);
    if (lighting_.ao_samples > 0) ambient_occlusion(pts, lit, rngs, ao, counts);
    for (int i = 0; i < kLanes; ++i)
      color[std::size_t(i)] =
          lit[std::size_t(i)]
              ? V3f(pts[std::size_t(i)].albedo * float(lighting_.ambient) * ao[std::size_t(i)])
              : V3f::Zero();
    for (const LightDesc& light : lights_) add_light(light, pts, lit, color, counts);
  }

  // `light` (its position in the render frame) as seen from sp (LightSample); a point light
  // falls off as intensity / r^2, r in world units.
  LightSample light_sample(const LightDesc& light, const ShadePoint& sp) const {
    LightSample ls;
    if (light.type == LightType::Directional) {
      ls.to_light = -light.direction.cast<float>().normalized();
      ls.irradiance = float(light.intensity);
    } else {
      V3f L = light.position.cast<float>() - sp.p;
      ls.distance = L.norm();
      if (!(ls.distance > 0)) return ls;  // the light sits on the point: no direction, no light
      L /= ls.distance;
      ls.to_light = L;
      const double r = world_from_render_.length(ls.distance);
      ls.irradiance = float(light.intensity / (r * r));
    }
    if (sp.ns.dot(ls.to_light) <= 0 || ls.irradiance <= 0) ls.irradiance = 0;
    return ls;
  }

  // Lambert plus Blinn-Phong (half vector between the light and the viewer) for light color
  // `lc` (color times irradiance) arriving from unit direction L.
  static V3f blinn_phong(const ShadePoint& sp, const V3f& L, const V3f& lc) {
    const float ndl = sp.ns.dot(L);
    const V3f h = (L + sp.view).normalized();
    const float spec = float(sp.material->specular) *
                       std::pow(std::max(0.f, sp.ns.dot(h)), float(sp.material->shininess));
    return (sp.albedo * ndl + V3f::Constant(spec)).cwiseProduct(lc);
  }

  // One light's share, added to `color`: lanes it faces send a shadow ray toward it (one packet),
  // and the unblocked ones get its Lambert + Blinn-Phong. The shadow ray starts eps_ off the
  // surface and, for a point light, stops short of the light by a relative 1e-4 and eps_.
  void add_light(const LightDesc& light, const std::array<ShadePoint, kLanes>& pts,
                 const std::array<bool, kLanes>& lit, std::array<V3f, kLanes>& color,
                 RayCounts& counts) const {
    WorldRayPacket shadow;
    // Incoherent on purpose: Embree 3.13.5 loops forever in coherent rtcOccluded16 on scenes
    // mixing a top-level user geometry with instanced ones (seen with bunny_error_levels.json).
    shadow.coherent = false;
    std::array<LightSample, kLanes> seen{};
    bool any = false;
    for (int i = 0; i < kLanes; ++i) {
      const auto l = std::size_t(i);
      if (!lit[l]) continue;
      const ShadePoint& sp = pts[l];
      seen[l] = light_sample(light, sp);
      if (seen[l].irradiance <= 0 || !light.shadows) continue;
      set_ray(shadow, l, sp.p + eps_ * sp.ng, seen[l].to_light,
              seen[l].distance * (1 - 1e-4f) - eps_);
      any = true;
    }
    std::array<bool, kLanes> blocked{};
    if (any) {
      tracer_.occluded(shadow, blocked);
      for (bool v : shadow.valid) counts.shadow += v;
    }
    for (int i = 0; i < kLanes; ++i) {
      const auto l = std::size_t(i);
      if (!lit[l] || seen[l].irradiance <= 0 || blocked[l]) continue;
      const V3f lc = light.color.cast<float>() * seen[l].irradiance;
      color[l] += blinn_phong(pts[l], seen[l].to_light, lc);
    }
  }

  // Per lit lane, the fraction of ao_samples cosine-weighted rays about the shading normal that
  // escape within ao_distance. One packet per AO sample, its lanes' directions drawn from each
  // lane's own stream.
  void ambient_occlusion(const std::array<ShadePoint, kLanes>& pts,
                         const std::array<bool, kLanes>& lit, std::array<SampleRng, kLanes>& rngs,
                         std::array<float, kLanes>& ao, RayCounts& counts) const {
    std::array<int, kLanes> open{};
    for (int j = 0; j < lighting_.ao_samples; ++j) {
      WorldRayPacket r;
      for (int i = 0; i < kLanes; ++i) {
        const auto l = std::size_t(i);
        if (!lit[l]) continue;
        const float u1 = rngs[l].next(), u2 = rngs[l].next();
        V3f d = cosine_direction(pts[l].ns, u1, u2);
        // Where the shading normal leans away from ng, d can point below the true surface:
        // trace along ng instead.
        if (d.dot(pts[l].ng) <= 0) d = pts[l].ng;
        set_ray(r, l, pts[l].p + eps_ * pts[l].ng, d.normalized(), ao_distance_);
      }
      std::array<bool, kLanes> blocked{};
      tracer_.occluded(r, blocked);
      for (int i = 0; i < kLanes; ++i) {
        counts.ao += r.valid[std::size_t(i)];
        open[std::size_t(i)] += r.valid[std::size_t(i)] && !blocked[std::size_t(i)];
      }
    }
    for (int i = 0; i < kLanes; ++i)
      ao[std::size_t(i)] = float(open[std::size_t(i)]) / float(lighting_.ao_samples);
  }

  const World& world_;
  const Tracer& tracer_;
  const Lighting& lighting_;
  const RenderOptions& opt_;
  std::pair<int, int> strata_;  // the spp samples' nx * ny grid of strata
  // In the render frame: the camera's eye, the lights (point lights' positions), the AO rays'
  // length and the offset of secondary rays.
  const Camera& camera_;
  Similarity world_from_render_;
  V3f eye_;
  std::vector<LightDesc> lights_;
  float ao_distance_;
  float eps_ = 1e-4f;
};

// normal and depth AOVs: replace the color by the raw buffer (still premultiplied by coverage).
// Normals map [-1, 1] to [0, 1] per channel; depth maps the covered pixels' nearest to 1 and
// farthest to 0.15, so the farthest surface stays distinct from the background's 0.
void show_aov(Framebuffer& fb, Aov aov) {
  if (aov == Aov::Normal) {
    for (std::size_t i = 0; i < fb.pixels(); ++i)
      for (int c = 0; c < 3; ++c)
        fb.rgb[3 * i + std::size_t(c)] =
            (0.5f * fb.normal[3 * i + std::size_t(c)] + 0.5f) * fb.alpha[i];
  } else if (aov == Aov::Depth) {
    float lo = std::numeric_limits<float>::infinity(), hi = 0;
    for (std::size_t i = 0; i < fb.pixels(); ++i)
      if (fb.alpha[i] > 0) lo = std::min(lo, fb.depth[i]), hi = std::max(hi, fb.depth[i]);
    const float range = hi > lo ? hi - lo : 1.f;
    for (std::size_t i = 0; i < fb.pixels(); ++i) {
      const float v = fb.alpha[i] > 0 ? 1.f - 0.85f * (fb.depth[i] - lo) / range : 0.f;
      for (int c = 0; c < 3; ++c) fb.rgb[3 * i + std::size_t(c)] = v * fb.alpha[i];
    }
  }
}

}  // namespace

namespace {

void check_options(const RenderOptions& opt) {
  if (opt.width < 1 || opt.height < 1) fail("render", "image size must be positive");
  if (opt.spp < 1) fail("render", "--spp must be at least 1");
}

int tiles_across(int pixels) { return (pixels + kTile - 1) / kTile; }

}  // namespace

Framebuffer render(const World& world, const Tracer& tracer, const Camera& camera,
                   const Lighting& lighting, const RenderOptions& opt, RenderStats& stats) {
  check_options(opt);
  Framebuffer fb(opt.width, opt.height);
  const Integrator integrator(world, tracer, camera, lighting, opt);
  const int tiles_x = (opt.width + kTile - 1) / kTile, tiles_y = (opt.height + kTile - 1) / kTile;
  const int tiles = tiles_x * tiles_y;
  std::atomic<std::uint64_t> primary{0}, shadow{0}, ao{0};
  util::ProgressBar bar("render", std::size_t(tiles), opt.progress);
  const auto t0 = std::chrono::steady_clock::now();
  tbb::task_arena arena(opt.threads > 0 ? opt.threads : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(
        tbb::blocked_range<int>(0, tiles, 1), [&](const tbb::blocked_range<int>& range) {
          RayCounts counts;  // summed locally, added to the shared atomics once per range
          for (int t = range.begin(); t != range.end(); ++t) {
            integrator.tile(t % tiles_x, t / tiles_x, fb, counts);
            bar.advance();
          }
          primary += counts.primary, shadow += counts.shadow, ao += counts.ao;
        });
  });
  bar.finish();
  stats.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  stats.primary_rays += primary, stats.shadow_rays += shadow, stats.ao_rays += ao;
  show_aov(fb, opt.aov);
  return fb;
}

Accumulation::Accumulation(const RenderOptions& options) { restart(options); }

void Accumulation::restart(const RenderOptions& options) {
  check_options(options);
  options_ = options;
  options_.progress = false;
  samples_ = 0, pass_tiles_ = 0;
  // Never shrunk: a viewer going between smaller moving frames and the full size would
  // construct the full size's sums again every time.
  const std::size_t needed = std::size_t(tiles()) * std::size_t(kTile * kTile);
  if (sums_.size() < needed) sums_.resize(needed);
}

Accumulation::~Accumulation() = default;
Accumulation::Accumulation(Accumulation&&) noexcept = default;
Accumulation& Accumulation::operator=(Accumulation&&) noexcept = default;

int Accumulation::tiles() const {
  return tiles_across(options_.width) * tiles_across(options_.height);
}

namespace {
// Samples [s0, s1) of tiles [first, last) into `sums` (the frame's, tile by tile). Each task owns
// whole tiles, as in render(): a tile's sums are one contiguous run.
void trace_tiles(const Integrator& integrator, const RenderOptions& options, PixelSum* sums,
                 int first, int last, int s0, int s1, RenderStats& stats) {
  const int tiles_x = tiles_across(options.width);
  std::atomic<std::uint64_t> primary{0}, shadow{0}, ao{0};
  const auto t0 = std::chrono::steady_clock::now();
  tbb::task_arena arena(options.threads > 0 ? options.threads : tbb::task_arena::automatic);
  auto trace_range = [&](const tbb::blocked_range<int>& range) {
    RayCounts counts;
    for (int t = range.begin(); t != range.end(); ++t) {
      PixelSum* tile = sums + std::size_t(t) * std::size_t(kTile * kTile);
      // A frame's first sample starts its sums (Accumulation::restart leaves the old ones).
      if (s0 == 0) std::fill(tile, tile + kTile * kTile, PixelSum{});
      integrator.trace(t % tiles_x, t / tiles_x, s0, s1, tile, counts);
    }
    primary += counts.primary, shadow += counts.shadow, ao += counts.ao;
  };
  arena.execute([&] { tbb::parallel_for(tbb::blocked_range<int>(first, last, 1), trace_range); });
  stats.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  stats.primary_rays += primary, stats.shadow_rays += shadow, stats.ao_rays += ao;
}
}  // namespace

int render_samples(const World& world, const Tracer& tracer, const Camera& camera,
                   const Lighting& lighting, int count, Accumulation& acc, RenderStats& stats) {
  const RenderOptions& opt = acc.options_;
  const int s0 = acc.samples_, s1 = std::min(opt.spp, s0 + std::max(count, 0));
  if (s1 <= s0) return 0;
  const Integrator integrator(world, tracer, camera, lighting, opt);
  int from = s0;
  if (acc.pass_tiles_ > 0) {  // the pass in parts first: its other tiles
    trace_tiles(integrator, opt, acc.sums_.data(), acc.pass_tiles_, acc.tiles(), s0, s0 + 1, stats);
    acc.pass_tiles_ = 0;
    from = s0 + 1;
  }
  if (from < s1) trace_tiles(integrator, opt, acc.sums_.data(), 0, acc.tiles(), from, s1, stats);
  acc.samples_ = s1;
  return s1 - s0;
}

int render_pass_part(const World& world, const Tracer& tracer, const Camera& camera,
                     const Lighting& lighting, int tile_count, Accumulation& acc,
                     RenderStats& stats) {
  if (acc.complete()) return 0;
  const int first = acc.pass_tiles_, last = std::min(acc.tiles(), first + std::max(tile_count, 0));
  if (last <= first) return 0;
  const Integrator integrator(world, tracer, camera, lighting, acc.options_);
  trace_tiles(integrator, acc.options_, acc.sums_.data(), first, last, acc.samples_,
              acc.samples_ + 1, stats);
  acc.pass_tiles_ = last;
  if (last == acc.tiles()) acc.pass_tiles_ = 0, ++acc.samples_;
  return last - first;
}

Framebuffer Accumulation::resolve() const {
  Framebuffer fb;
  resolve(fb);
  return fb;
}

void Accumulation::resolve(Framebuffer& fb) const {
  if (samples_ < 1) throw std::logic_error("Accumulation::resolve: no samples traced yet");
  if (fb.width != options_.width || fb.height != options_.height)
    fb = Framebuffer(options_.width, options_.height);
  const int tiles_x = tiles_across(options_.width);
  tbb::task_arena arena(options_.threads > 0 ? options_.threads : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(
        tbb::blocked_range<int>(0, tiles(), 16), [&](const tbb::blocked_range<int>& range) {
          for (int t = range.begin(); t != range.end(); ++t)
            store_tile(options_, t % tiles_x, t / tiles_x,
                       &sums_[std::size_t(t) * std::size_t(kTile * kTile)], samples_, fb);
        });
  });
  show_aov(fb, options_.aov);
}

}  // namespace quadrics::renderer
