// The Embree user-geometry callbacks. Hot path: no allocation, no virtual calls. The lanes of a
// packet run the vector kernel eight at a time (quadrics::core::intersect_packet8, with the
// cell's padded box precomputed in GeometryData; for a blended set, whose primitives are the
// blend's regions, the region's first test region_may_hit8, then the search lane by lane), single
// rays the scalar form of the same kernels; both compute the same IEEE operations per lane on the
// same float inputs, so single rays, packets and streams give bit-identical hits whatever the
// packet width Embree chooses.
#include <cmath>
#include <limits>

#include "geometry_data.hpp"
#include "quadric_core/intersect.hpp"
#include "quadric_core/intersect_packet.hpp"

namespace embree_quadrics::callbacks {
namespace {

constexpr unsigned kMaxPacket = 16;  // widest packet Embree 3 sends (rtcIntersect16, AVX-512)
constexpr unsigned kHitWords = 7 + RTC_MAX_INSTANCE_LEVEL_COUNT;  // floats per RTCHit lane

const GeometryData& data_of(void* user) { return *static_cast<const GeometryData*>(user); }

// A hit packet of width N <= kMaxPacket on the stack: the candidate hits handed to filters.
struct HitBuffer {
  alignas(64) float words[kMaxPacket * kHitWords];
  RTCHitN* get() { return reinterpret_cast<RTCHitN*>(words); }
};

// Lane i of the candidate hit packet from the kernel's hit (t, gradient, u, v).
void write_candidate(RTCHitN* h, unsigned N, unsigned i, double gx, double gy, double gz, double u,
                     double v, unsigned prim_id, unsigned geom_id,
                     const RTCIntersectContext* context) {
  // The gradient in the normalized frame points the same way as in input coordinates (the
  // map is a positive uniform scale). Normalized in double so float never under/overflows.
  const double len = std::sqrt(gx * gx + gy * gy + gz * gz);
  const double inv = len > 0 ? 1.0 / len : 0.0;
  RTCHitN_Ng_x(h, N, i) = float(gx * inv);
  RTCHitN_Ng_y(h, N, i) = float(gy * inv);
  RTCHitN_Ng_z(h, N, i) = float(gz * inv);
  RTCHitN_u(h, N, i) = float(u);
  RTCHitN_v(h, N, i) = float(v);
  RTCHitN_primID(h, N, i) = prim_id;
  RTCHitN_geomID(h, N, i) = geom_id;
  for (unsigned l = 0; l < RTC_MAX_INSTANCE_LEVEL_COUNT; ++l)
    RTCHitN_instID(h, N, i, l) = context->instID[l];
}

void copy_hit(RTCHitN* from, RTCHitN* to, unsigned N, unsigned i) {
  RTCHitN_Ng_x(to, N, i) = RTCHitN_Ng_x(from, N, i);
  RTCHitN_Ng_y(to, N, i) = RTCHitN_Ng_y(from, N, i);
  RTCHitN_Ng_z(to, N, i) = RTCHitN_Ng_z(from, N, i);
  RTCHitN_u(to, N, i) = RTCHitN_u(from, N, i);
  RTCHitN_v(to, N, i) = RTCHitN_v(from, N, i);
  RTCHitN_primID(to, N, i) = RTCHitN_primID(from, N, i);
  RTCHitN_geomID(to, N, i) = RTCHitN_geomID(from, N, i);
  for (unsigned l = 0; l < RTC_MAX_INSTANCE_LEVEL_COUNT; ++l)
    RTCHitN_instID(to, N, i, l) = RTCHitN_instID(from, N, i, l);
}

// Visits the set bits of `mask` (lane indices), lowest first.
template <typename Fn>
void for_each_lane(unsigned mask, Fn fn) {
  for (; mask != 0; mask &= mask - 1) fn(unsigned(__builtin_ctz(mask)));
}

// Lane state shared by intersect and occluded, structure of arrays: the lanes' rays in the
// model's normalized frame (t is unchanged by the uniform map), in packets of eight for the
// vector kernel; which lanes still look for a hit in this cell (a bit mask) and from which t
// on; and the candidate each one offers to the filters. Nothing is zero-filled beyond the
// lanes of the packets in use: this lives on the stack of every callback call.
struct Lanes {
  static constexpr unsigned kPackets = kMaxPacket / 8;
  static_assert(kMaxPacket % 8 == 0);
  quadrics::core::RayPacket8 ray[kPackets];
  quadrics::core::HitPacket8 hit[kPackets];
  unsigned pending = 0;  // bit i: lane i still looks for a hit
  unsigned packets = 0;  // packets in use: ceil(N / 8)
  quadrics::core::PacketKernelFn kernel = nullptr;
  int offered[kMaxPacket];  // filter valid mask: -1 offered (and accepted), 0 not
  float saved_tfar[kMaxPacket];
  HitBuffer candidates;

  double& at(double (quadrics::core::RayPacket8::*field)[8], unsigned i) {
    return (ray[i / 8].*field)[i % 8];
  }
  double hit_at(double (quadrics::core::HitPacket8::*field)[8], unsigned i) const {
    return (hit[i / 8].*field)[i % 8];
  }

  void load(const GeometryData& g, RTCRayN* rays, unsigned N, const int* valid) {
    using P = quadrics::core::RayPacket8;
    const quadrics::core::ModelTransform& t = g.transform;
    pending = 0;
    packets = (N + 7) / 8;
    kernel = g.packet_kernel;
    for (unsigned i = 0; i < N; ++i) {
      if (valid[i] != 0 && (RTCRayN_mask(rays, N, i) & g.mask) != 0) pending |= 1u << i;
      // Every lane is loaded, active or not, so the vector kernel only ever reads numbers.
      at(&P::ox, i) = t.to_normalized(double(RTCRayN_org_x(rays, N, i)), 0);
      at(&P::oy, i) = t.to_normalized(double(RTCRayN_org_y(rays, N, i)), 1);
      at(&P::oz, i) = t.to_normalized(double(RTCRayN_org_z(rays, N, i)), 2);
      at(&P::dx, i) = t.direction_to_normalized(double(RTCRayN_dir_x(rays, N, i)));
      at(&P::dy, i) = t.direction_to_normalized(double(RTCRayN_dir_y(rays, N, i)));
      at(&P::dz, i) = t.direction_to_normalized(double(RTCRayN_dir_z(rays, N, i)));
      at(&P::tnear, i) = RTCRayN_tnear(rays, N, i);
      at(&P::tfar, i) = RTCRayN_tfar(rays, N, i);
    }
    if (N == 1) return;  // the scalar kernel reads lane 0 only
    for (unsigned i = N; i < 8 * packets; ++i)
      for (auto field : {&P::ox, &P::oy, &P::oz, &P::dx, &P::dy, &P::dz, &P::tnear, &P::tfar})
        at(field, i) = 0;
  }

  // Lane i alone through the scalar form of the surface's kernel (CellSet::intersect, or
  // intersect_region on a blended set): single rays (rtcIntersect1 / rtcOccluded1) and every
  // lane of a blended surface, whose search walks a different number of pieces per lane. The
  // same arithmetic as the packet kernel on a clipped cell, so lanes agree bit for bit
  // whichever path they take. With `tested`, the lane has passed the region's first test
  // (region_may_hit8).
  bool intersect_lane(const GeometryData& g, unsigned prim_id, unsigned i, bool tested = false) {
    const quadrics::core::CellSet& set = *g.cell_set;
    using P = quadrics::core::RayPacket8;
    using H = quadrics::core::HitPacket8;
    quadrics::core::LaneHit<double> h;
    const quadrics::core::LaneRay<double> r{at(&P::ox, i),    at(&P::oy, i),  at(&P::oz, i),
                                            at(&P::dx, i),    at(&P::dy, i),  at(&P::dz, i),
                                            at(&P::tnear, i), at(&P::tfar, i)};
    const bool found = set.blend() ? set.intersect_region(g.regions[prim_id], r, h, tested)
                                   : set.intersect(prim_id, r, h);
    if (!found) return false;
    H& out = hit[i / 8];
    const unsigned l = i % 8;
    out.t[l] = h.t, out.gx[l] = h.gx, out.gy[l] = h.gy, out.gz[l] = h.gz;
    out.u[l] = h.u, out.v[l] = h.v;
    return true;
  }

  // Runs the kernel on the pending lanes (a lane that misses stops pending), then offers their
  // hits to the filters. Returns whether any lane has a candidate; its t is the ray's tfar
  // while the filters look at it (Embree's convention).
  bool offer(const GeometryData& g, RTCRayN* rays, unsigned N, unsigned prim_id, unsigned geom_id,
             const RTCIntersectContext* context) {
    using H = quadrics::core::HitPacket8;
    const quadrics::core::CellSet& set = *g.cell_set;
    if (N == 1) {
      pending = pending != 0 && intersect_lane(g, prim_id, 0) ? 1u : 0u;
    } else if (const quadrics::core::Blend* blend = set.blend()) {
      // Eight lanes at a time through the region's first test, which most lanes fail; the rest
      // one by one through the search.
      const std::uint32_t region = g.regions[prim_id];
      unsigned found = 0;
      for (unsigned p = 0; p < packets; ++p) {
        const unsigned active = (pending >> (8 * p)) & 0xFFu;
        if (active == 0) continue;
        const unsigned may = g.region_may_hit(*blend, g.cells, region, ray[p], active) << (8 * p);
        for_each_lane(may, [&](unsigned i) {
          if (intersect_lane(g, prim_id, i, true)) found |= 1u << i;
        });
      }
      pending = found;
    } else {
      const quadrics::Box3& box = g.padded_boxes[prim_id];
      const quadrics::core::ClippedQuadric& cell = g.cells[prim_id].surface;
      unsigned found = 0;
      for (unsigned p = 0; p < packets; ++p) {
        const unsigned active = (pending >> (8 * p)) & 0xFFu;
        if (active != 0) found |= kernel(box, cell, ray[p], active, hit[p]) << (8 * p);
      }
      pending = found;
    }
    if (pending == 0) return false;
    const unsigned cell = cell_of(g, prim_id);  // the hits' primID
    for (unsigned i = 0; i < N; ++i) offered[i] = 0;
    for_each_lane(pending, [&](unsigned i) {
      write_candidate(candidates.get(), N, i, hit_at(&H::gx, i), hit_at(&H::gy, i),
                      hit_at(&H::gz, i), hit_at(&H::u, i), hit_at(&H::v, i), cell, geom_id,
                      context);
      offered[i] = -1;
      float& ray_tfar = RTCRayN_tfar(rays, N, i);
      saved_tfar[i] = ray_tfar;
      ray_tfar = float(hit_at(&H::t, i));  // <= the old tfar: a float >= hit t
    });
    return true;
  }

  // A rejected lane gets its tfar back and looks past the rejected root next round. The gap
  // (1e-7 of the cell's diagonal along the ray) is far above the kernel's rounding, so the
  // same root is never offered twice; two roots closer than that are one grazing contact.
  void reject(const quadrics::core::ClippedQuadric& cell, RTCRayN* rays, unsigned N, unsigned i) {
    using P = quadrics::core::RayPacket8;
    RTCRayN_tfar(rays, N, i) = saved_tfar[i];
    const double dx = at(&P::dx, i), dy = at(&P::dy, i), dz = at(&P::dz, i);
    const double speed = std::sqrt(dx * dx + dy * dy + dz * dz);
    const double gap = 1e-7 * cell.box.diagonal() / speed;
    const double t = hit_at(&quadrics::core::HitPacket8::t, i);
    at(&P::tnear, i) =
        std::max(t + gap, std::nextafter(t, std::numeric_limits<double>::infinity()));
  }
};

// Returns whether any lane accepted a hit.
bool intersect_lanes(const RTCIntersectFunctionNArguments* args, RTCRayN* rays, RTCHitN* hits,
                     unsigned N, const int* valid) {
  const GeometryData& g = data_of(args->geometryUserPtr);
  const quadrics::core::ClippedQuadric& cell = g.cells[cell_of(g, args->primID)].surface;
  Lanes lanes;
  lanes.load(g, rays, N, valid);
  bool accepted = false;
  while (lanes.offer(g, rays, N, args->primID, args->geomID, args->context)) {
    RTCFilterFunctionNArguments filter{lanes.offered, args->geometryUserPtr,  args->context,
                                       rays,          lanes.candidates.get(), N};
    rtcFilterIntersection(args, &filter);
    for_each_lane(lanes.pending, [&](unsigned i) {
      if (lanes.offered[i] != 0) {
        copy_hit(lanes.candidates.get(), hits, N, i);
        lanes.pending &= ~(1u << i);  // the nearest remaining root was accepted
        accepted = true;
      } else {
        lanes.reject(cell, rays, N, i);
      }
    });
  }
  return accepted;
}

void occluded_lanes(const RTCOccludedFunctionNArguments* args, RTCRayN* rays, unsigned N,
                    const int* valid) {
  const GeometryData& g = data_of(args->geometryUserPtr);
  const quadrics::core::ClippedQuadric& cell = g.cells[cell_of(g, args->primID)].surface;
  Lanes lanes;
  lanes.load(g, rays, N, valid);
  while (lanes.offer(g, rays, N, args->primID, args->geomID, args->context)) {
    RTCFilterFunctionNArguments filter{lanes.offered, args->geometryUserPtr,  args->context,
                                       rays,          lanes.candidates.get(), N};
    rtcFilterOcclusion(args, &filter);
    for_each_lane(lanes.pending, [&](unsigned i) {
      if (lanes.offered[i] != 0) {
        RTCRayN_tfar(rays, N, i) = -std::numeric_limits<float>::infinity();  // occluded
        lanes.pending &= ~(1u << i);
      } else {
        lanes.reject(cell, rays, N, i);
      }
    });
  }
}

// Outward rounding so the float box Embree stores contains the double box.
float round_down(double x) {
  float f = float(x);
  if (double(f) > x) f = std::nextafter(f, -std::numeric_limits<float>::infinity());
  return f;
}
float round_up(double x) {
  float f = float(x);
  if (double(f) < x) f = std::nextafter(f, std::numeric_limits<float>::infinity());
  return f;
}

}  // namespace

void bounds(const RTCBoundsFunctionArguments* args) {
  const GeometryData& g = data_of(args->geometryUserPtr);
  const quadrics::Box3& box = g.surface_boxes[args->primID];
  const quadrics::core::ModelTransform& t = g.transform;
  // Pad by a small fraction of the cell (far above the roots' rounding) so Embree's float
  // culling never drops a hit the kernel would report.
  const double pad = 1e-6 * g.cells[cell_of(g, args->primID)].surface.box.diagonal() * t.scale();
  float lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = round_down(t.to_input(box.lo[a], a) - pad);
    hi[a] = round_up(t.to_input(box.hi[a], a) + pad);
  }
  RTCBounds* b = args->bounds_o;
  b->lower_x = lo[0];
  b->lower_y = lo[1];
  b->lower_z = lo[2];
  b->upper_x = hi[0];
  b->upper_y = hi[1];
  b->upper_z = hi[2];
}

void intersect(const RTCIntersectFunctionNArguments* args) {
  const unsigned N = args->N;
  RTCRayN* rays = RTCRayHitN_RayN(args->rayhit, N);
  RTCHitN* hits = RTCRayHitN_HitN(args->rayhit, N);
  if (N <= kMaxPacket) {
    intersect_lanes(args, rays, hits, N, args->valid);
    return;
  }
  // Wider than any packet Embree 3 sends today: one lane at a time through a local ray.
  const int active = -1;
  for (unsigned i = 0; i < N; ++i) {
    if (args->valid[i] == 0) continue;
    RTCRayHit rh = rtcGetRayHitFromRayHitN(args->rayhit, N, i);
    if (!intersect_lanes(args, reinterpret_cast<RTCRayN*>(&rh.ray),
                         reinterpret_cast<RTCHitN*>(&rh.hit), 1, &active))
      continue;
    RTCRayN_tfar(rays, N, i) = rh.ray.tfar;
    rtcCopyHitToHitN(hits, &rh.hit, N, i);
  }
}

void occluded(const RTCOccludedFunctionNArguments* args) {
  const unsigned N = args->N;
  if (N <= kMaxPacket) return occluded_lanes(args, args->ray, N, args->valid);
  const int active = -1;
  for (unsigned i = 0; i < N; ++i) {
    if (args->valid[i] == 0) continue;
    RTCRay ray = rtcGetRayFromRayN(args->ray, N, i);
    occluded_lanes(args, reinterpret_cast<RTCRayN*>(&ray), 1, &active);
    RTCRayN_tfar(args->ray, N, i) = ray.tfar;
  }
}

}  // namespace embree_quadrics::callbacks
