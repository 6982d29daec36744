// The Embree back end: one Embree scene built from a World, and the integrator's 16-lane packets
// answered with rtcIntersect/rtcOccluded 1, 4, 8 or 16.
//
// Scene layout. Everything is in the render frame (World::render_from_world: the world centred
// and scaled to O(1), so Embree's float rays and bounds hold any scale a double does). Each
// prototype (a loaded shape) becomes one Embree geometry: quadrics the plugin's user geometry,
// reading the prototype's CellSet in place; meshes and planes Embree triangles; a sphere one
// Embree sphere point. A surface placed in its prototype's own space (baked meshes and planes;
// quadrics and spheres with the identity transform) attaches that geometry, built in the render
// frame (the plugin placed by render_from_world after the model's transform), to the top-level
// scene directly. The instanced surfaces of a prototype share one scene holding its geometry
// alone, built in the prototype's own frame (a quadrics model's normalized frame, the unit cube;
// a mesh's or sphere's object space), each placed by an RTC_GEOMETRY_TYPE_INSTANCE whose matrix
// is render_from_world * to_world * (prototype frame to object space), composed in double: a
// field of 1000 bunnies is one CellSet, one BVH over its cells and 1000 instance leaves in the
// top-level BVH.
//
// From a hit back to its surface. Embree reports geomID as the geometry's ID in the scene it was
// hit in, which for an instanced hit is the prototype scene (where it is always 0), and
// instID[0] as the instance's ID in the top-level scene (RTC_INVALID_GEOMETRY_ID for a direct
// hit). So the top-level ID, instID[0] if set and else geomID, names the surface, and
// surface_of_geom_ maps it to World::surfaces. primID is the cell index in the CellSet's order
// (quadrics) or the triangle index (meshes). Ng is in the object space of the geometry hit
// (Embree does not carry it through instances) and unnormalized for triangles, so it is mapped by
// the surface's inverse transpose and normalized.
#include "renderer/embree_tracer.hpp"

#include <chrono>
#include <cmath>
#include <limits>
#include <type_traits>

#include "util/error.hpp"

namespace quadrics::renderer {

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Primary rays of a 4x4 pixel block start at the eye in nearby directions, which Embree's
// coherent traversal exploits; shadow and AO rays are sent incoherent (render.cpp says why).
RTCIntersectContext context(bool coherent) {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags =
      coherent ? RTC_INTERSECT_CONTEXT_FLAG_COHERENT : RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
  return ctx;
}

// Fills lanes [first, first + N) of an RTCRayN-like struct from the packet. An invalid lane also
// gets the empty segment tfar = -inf, so no code path that skips the valid mask can hit with it;
// occlusion is then read as tfar == -inf on valid lanes only (Embree's mark of an occluded ray).
template <int N, typename R>
void fill_rays(const WorldRayPacket& p, int first, R& r, int* valid) {
  for (int i = 0; i < N; ++i) {
    const int l = first + i;
    valid[i] = p.valid[std::size_t(l)] ? -1 : 0;
    r.org_x[i] = p.ox[l], r.org_y[i] = p.oy[l], r.org_z[i] = p.oz[l];
    r.dir_x[i] = p.dx[l], r.dir_y[i] = p.dy[l], r.dir_z[i] = p.dz[l];
    r.tnear[i] = p.tnear[l],
    r.tfar[i] = p.valid[std::size_t(l)] ? p.tfar[l] : -std::numeric_limits<float>::infinity();
    r.time[i] = 0, r.mask[i] = 0xFFFFFFFFu, r.id[i] = unsigned(l), r.flags[i] = 0;
  }
}

bool any_valid(const WorldRayPacket& p, int first, int n) {
  for (int i = first; i < first + n; ++i)
    if (p.valid[std::size_t(i)]) return true;
  return false;
}

// One Embree sphere point: center and radius, placed by `place` (the identity for the object
// space), in a float4 vertex.
RTCGeometry new_sphere(RTCDevice device, const Prototype& p, const Similarity& place) {
  RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_SPHERE_POINT);
  auto* v = static_cast<float*>(
      rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4, 16, 1));
  const Vec3 c = place.point(p.center);
  v[0] = float(c.x()), v[1] = float(c.y()), v[2] = float(c.z()),
  v[3] = float(place.length(p.radius));
  return g;
}

// The prototype's mesh, its vertices placed by `place`, copied into Embree's own vertex and
// index buffers. Vertex indices are checked here because Embree would read out of its buffer on
// a bad one.
RTCGeometry new_triangles(RTCDevice device, const Prototype& p, const Similarity& place) {
  RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(
      g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 12, p.mesh.vertices.size()));
  for (std::size_t i = 0; i < p.mesh.vertices.size(); ++i) {
    const auto& a = p.mesh.vertices[i];
    const Vec3 q = place.point(Vec3(a[0], a[1], a[2]));
    for (int k = 0; k < 3; ++k) v[3 * i + std::size_t(k)] = float(q[k]);
  }
  auto* t = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
      g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 12, p.mesh.triangles.size()));
  for (std::size_t i = 0; i < p.mesh.triangles.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t idx = p.mesh.triangles[i][std::size_t(k)];
      if (idx >= p.mesh.vertices.size())
        fail(p.path, "triangle " + std::to_string(i) + " uses vertex " + std::to_string(idx) +
                         " of " + std::to_string(p.mesh.vertices.size()));
      t[3 * i + std::size_t(k)] = idx;
    }
  return g;
}

}  // namespace

std::size_t EmbreeTracer::geometry_bytes() const {
  std::size_t bytes = 0;
  for (const embree_quadrics::QuadricGeometry& g : quadrics_) bytes += g.memory_bytes();
  return bytes;
}

// Embree calls this from its build threads before each allocation (bytes > 0) and after each
// free (bytes < 0). The peak, Embree's own memory for BVHs and buffers, is accel_bytes().
// Returning true lets the allocation proceed.
bool EmbreeTracer::monitor(void* counter, ssize_t bytes, bool /*post*/) {
  auto* m = static_cast<MemoryCounter*>(counter);
  const long long now = m->current.fetch_add(bytes) + bytes;
  long long peak = m->peak.load();
  while (now > peak && !m->peak.compare_exchange_weak(peak, now)) {
  }
  return true;
}

EmbreeTracer::EmbreeTracer(const World& world, int packet_width, int threads)
    : world_(world),
      width_(packet_width),
      memory_(std::make_unique<MemoryCounter>()),
      device_(threads > 0 ? "threads=" + std::to_string(threads) : std::string()) {
  if (width_ != 1 && width_ != 4 && width_ != 8 && width_ != 16)
    fail("--packet", "expected 1, 4, 8 or 16, got " + std::to_string(width_));
  rtcSetDeviceMemoryMonitorFunction(device_.get(), &EmbreeTracer::monitor, memory_.get());
  quadrics_.reserve(2 * world.prototypes.size());  // at most one direct and one instanced each
  scene_ = rtcNewScene(device_.get());
  const auto t0 = std::chrono::steady_clock::now();
  for (std::uint32_t pi = 0; pi < world.prototypes.size(); ++pi) attach_prototype(pi);
  rtcCommitScene(scene_);
  build_seconds_ = seconds_since(t0);
  device_.check();
}

EmbreeTracer::~EmbreeTracer() {
  if (scene_) rtcReleaseScene(scene_);
  for (RTCScene s : prototype_scenes_) rtcReleaseScene(s);
  for (RTCGeometry g : geometries_) rtcReleaseGeometry(g);
}

std::string EmbreeTracer::name() const {
  return width_ == 1 ? "embree (single rays)"
                     : "embree (" + std::to_string(width_) + "-wide packets)";
}

// Makes the prototype's geometry, if any surface places it, and attaches it for each such
// surface: built in the render frame and attached to the top-level scene directly, or built in the
// prototype's frame and placed through an instance (a prototype placed both ways gets both).
void EmbreeTracer::attach_prototype(std::uint32_t prototype) {
  std::vector<std::uint32_t> direct, instanced;
  for (std::uint32_t si = 0; si < world_.surfaces.size(); ++si)
    if (world_.surfaces[si].prototype == prototype)
      (world_.surfaces[si].instanced ? instanced : direct).push_back(si);
  const Prototype& p = world_.prototypes[prototype];
  if (!direct.empty()) {
    RTCGeometry g = make_geometry(p, /*render_frame=*/true);
    for (std::uint32_t si : direct) add_surface_id(rtcAttachGeometry(scene_, g), si);
  }
  if (!instanced.empty()) attach_instances(make_geometry(p, /*render_frame=*/false), instanced);
}

// One scene holding `g` alone, and per surface an instance of it placed by render_from_world *
// to_world * (the prototype's frame to its object space: a quadrics model's transform), composed
// in double and handed to Embree as column-major floats.
void EmbreeTracer::attach_instances(RTCGeometry g, const std::vector<std::uint32_t>& surfaces) {
  RTCScene proto = rtcNewScene(device_.get());
  prototype_scenes_.push_back(proto);
  rtcAttachGeometry(proto, g);
  rtcCommitScene(proto);
  for (std::uint32_t si : surfaces) {
    RTCGeometry inst = rtcNewGeometry(device_.get(), RTC_GEOMETRY_TYPE_INSTANCE);
    rtcSetGeometryInstancedScene(inst, proto);
    const Surface& s = world_.surfaces[si];
    const Prototype& p = world_.prototypes[s.prototype];
    Affine object_from_frame = Affine::Identity();
    if (p.type == ShapeType::Quadrics) {
      const core::ModelTransform& t = p.cells->transform();
      object_from_frame = Similarity(t.scale(), t.offset()).affine();
    }
    const Affine placed = world_.render_from_world.affine() * s.to_world * object_from_frame;
    const Eigen::Matrix4f m = placed.matrix().cast<float>();
    rtcSetGeometryTransform(inst, 0, RTC_FORMAT_FLOAT4X4_COLUMN_MAJOR, m.data());
    rtcCommitGeometry(inst);
    add_surface_id(rtcAttachGeometry(scene_, inst), si);
    rtcReleaseGeometry(inst);  // the scene holds it
  }
}

void EmbreeTracer::add_surface_id(unsigned geom_id, std::uint32_t surface) {
  if (surface_of_geom_.size() <= geom_id) surface_of_geom_.resize(geom_id + 1, 0);
  surface_of_geom_[geom_id] = surface;
}

// The prototype's geometry in the render frame (its object space is then the world's, as for
// every surface attached directly), or in its own frame for instances (a quadrics model's
// normalized frame, where its cells are O(1) whatever its input scale; a mesh's or sphere's
// object space). Quadrics geometries are owned by their QuadricGeometry (quadrics_); the others
// are kept in geometries_ with the one reference rtcNewGeometry gave, released by the destructor.
RTCGeometry EmbreeTracer::make_geometry(const Prototype& p, bool render_frame) {
  const Similarity place = render_frame ? world_.render_from_world : Similarity();
  if (p.type == ShapeType::Quadrics) {
    quadrics_.emplace_back(device_.get(), p.cells,
                           render_frame ? place * p.cells->transform() : core::ModelTransform());
    return quadrics_.back().get();
  }
  RTCGeometry g = p.type == ShapeType::Sphere ? new_sphere(device_.get(), p, place)
                                              : new_triangles(device_.get(), p, place);
  rtcCommitGeometry(g);
  geometries_.push_back(g);
  device_.check();
  return g;
}

void EmbreeTracer::resolve(WorldHitPacket& h, int lane, unsigned geom_id, unsigned inst_id, float t,
                           float ngx, float ngy, float ngz, float u, float v, unsigned prim) const {
  const auto l = std::size_t(lane);
  if (geom_id == RTC_INVALID_GEOMETRY_ID) {
    h.hit[l] = false;
    return;
  }
  const std::uint32_t s = surface_of_geom_[inst_id != RTC_INVALID_GEOMETRY_ID ? inst_id : geom_id];
  const Eigen::Vector3d n =
      (world_.surfaces[s].normal_to_world * Eigen::Vector3d(ngx, ngy, ngz)).normalized();
  h.hit[l] = true;
  h.t[l] = t;
  h.nx[l] = float(n.x()), h.ny[l] = float(n.y()), h.nz[l] = float(n.z());
  h.u[l] = u, h.v[l] = v;
  h.surface[l] = s;
  h.prim[l] = prim;
}

namespace {

// Lanes [first, first + N) through one rtcIntersectN (`trace`), each lane's result handed to
// `resolve`; lanes invalid in the packet resolve as misses. geomID and instID start invalid, as
// Embree requires; a lane that hits nothing keeps them so.
template <int N, typename RH, typename Fn>
void intersect_chunk(const WorldRayPacket& p, int first, RTCScene scene, RTCIntersectContext& ctx,
                     Fn&& trace, const auto& resolve) {
  alignas(64) RH rh;
  alignas(64) int valid[N];
  fill_rays<N>(p, first, rh.ray, valid);
  for (int i = 0; i < N; ++i)
    rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID, rh.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
  trace(valid, scene, &ctx, &rh);
  for (int i = 0; i < N; ++i)
    resolve(first + i, valid[i] ? rh.hit.geomID[i] : RTC_INVALID_GEOMETRY_ID, rh.hit.instID[0][i],
            rh.ray.tfar[i], rh.hit.Ng_x[i], rh.hit.Ng_y[i], rh.hit.Ng_z[i], rh.hit.u[i],
            rh.hit.v[i], rh.hit.primID[i]);
}

// Lane `lane` (valid: the caller skipped it otherwise) through rtcIntersect1.
void intersect_single(const WorldRayPacket& p, int lane, RTCScene scene, RTCIntersectContext& ctx,
                      const auto& resolve) {
  RTCRayHit rh;
  const auto l = std::size_t(lane);
  rh.ray.org_x = p.ox[l], rh.ray.org_y = p.oy[l], rh.ray.org_z = p.oz[l];
  rh.ray.dir_x = p.dx[l], rh.ray.dir_y = p.dy[l], rh.ray.dir_z = p.dz[l];
  rh.ray.tnear = p.tnear[l], rh.ray.tfar = p.tfar[l], rh.ray.time = 0, rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.id = unsigned(lane), rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID, rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(scene, &ctx, &rh);
  resolve(lane, rh.hit.geomID, rh.hit.instID[0], rh.ray.tfar, rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z,
          rh.hit.u, rh.hit.v, rh.hit.primID);
}

// Lanes [first, first + N) through one rtcOccludedN; Embree sets tfar = -inf on occluded rays.
template <int N, typename R, typename Fn>
void occluded_chunk(const WorldRayPacket& p, int first, RTCScene scene, RTCIntersectContext& ctx,
                    Fn&& trace, std::array<bool, kLanes>& blocked) {
  alignas(64) R r;
  alignas(64) int valid[N];
  fill_rays<N>(p, first, r, valid);
  trace(valid, scene, &ctx, &r);
  for (int i = 0; i < N; ++i)
    blocked[std::size_t(first + i)] =
        valid[i] && r.tfar[i] == -std::numeric_limits<float>::infinity();
}

// Lane `lane` (valid) through rtcOccluded1.
bool occluded_single(const WorldRayPacket& p, int lane, RTCScene scene, RTCIntersectContext& ctx) {
  RTCRay r;
  const auto l = std::size_t(lane);
  r.org_x = p.ox[l], r.org_y = p.oy[l], r.org_z = p.oz[l];
  r.dir_x = p.dx[l], r.dir_y = p.dy[l], r.dir_z = p.dz[l];
  r.tnear = p.tnear[l], r.tfar = p.tfar[l], r.time = 0, r.mask = 0xFFFFFFFFu, r.id = unsigned(lane),
  r.flags = 0;
  rtcOccluded1(scene, &ctx, &r);
  return r.tfar == -std::numeric_limits<float>::infinity();
}

// The ray types and the rtcIntersectN / rtcOccludedN of packet width N (4, 8 or 16).
template <int N>
struct EmbreePacket {
  static_assert(N == 4 || N == 8 || N == 16);
  template <typename T4, typename T8, typename T16>
  using Pick = std::conditional_t<N == 4, T4, std::conditional_t<N == 8, T8, T16>>;
  using RayHit = Pick<RTCRayHit4, RTCRayHit8, RTCRayHit16>;
  using Ray = Pick<RTCRay4, RTCRay8, RTCRay16>;
  static constexpr auto intersect() {
    if constexpr (N == 4)
      return &rtcIntersect4;
    else if constexpr (N == 8)
      return &rtcIntersect8;
    else
      return &rtcIntersect16;
  }
  static constexpr auto occluded() {
    if constexpr (N == 4)
      return &rtcOccluded4;
    else if constexpr (N == 8)
      return &rtcOccluded8;
    else
      return &rtcOccluded16;
  }
};

// The 16 lanes go to Embree in chunks of the packet width: one rtcIntersect16, two 8s, four 4s
// or sixteen single rays. trace(first, width) runs on each chunk [first, first + N) holding a
// valid lane, with width = std::integral_constant<int, N>; clear(first, N) on the others (past
// the image's edge: nothing to trace).
template <typename Trace, typename Clear>
void for_each_chunk(const WorldRayPacket& p, int width, Trace&& trace, Clear&& clear) {
  for (int first = 0; first < kLanes; first += width) {
    if (!any_valid(p, first, width)) {
      clear(first, width);
      continue;
    }
    switch (width) {
      case 16:
        trace(first, std::integral_constant<int, 16>{});
        break;
      case 8:
        trace(first, std::integral_constant<int, 8>{});
        break;
      case 4:
        trace(first, std::integral_constant<int, 4>{});
        break;
      default:
        trace(first, std::integral_constant<int, 1>{});
    }
  }
}

}  // namespace

void EmbreeTracer::intersect(const WorldRayPacket& p, WorldHitPacket& h) const {
  RTCIntersectContext ctx = context(p.coherent);
  auto res = [&](int lane, unsigned g, unsigned inst, float t, float x, float y, float z, float u,
                 float v, unsigned prim) { resolve(h, lane, g, inst, t, x, y, z, u, v, prim); };
  for_each_chunk(
      p, width_,
      [&](int first, auto width) {
        constexpr int N = decltype(width)::value;
        if constexpr (N == 1) {
          intersect_single(p, first, scene_, ctx, res);
        } else {
          using E = EmbreePacket<N>;
          intersect_chunk<N, typename E::RayHit>(p, first, scene_, ctx, E::intersect(), res);
        }
      },
      [&](int first, int n) {
        for (int i = first; i < first + n; ++i) h.hit[std::size_t(i)] = false;
      });
}

void EmbreeTracer::occluded(const WorldRayPacket& p, std::array<bool, kLanes>& blocked) const {
  RTCIntersectContext ctx = context(p.coherent);
  for_each_chunk(
      p, width_,
      [&](int first, auto width) {
        constexpr int N = decltype(width)::value;
        if constexpr (N == 1) {
          blocked[std::size_t(first)] = occluded_single(p, first, scene_, ctx);
        } else {
          using E = EmbreePacket<N>;
          occluded_chunk<N, typename E::Ray>(p, first, scene_, ctx, E::occluded(), blocked);
        }
      },
      [&](int first, int n) {
        for (int i = first; i < first + n; ++i) blocked[std::size_t(i)] = false;
      });
}

}  // namespace quadrics::renderer
