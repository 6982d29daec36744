// The Embree user-geometry callbacks. Hot path: no allocation, no virtual calls. Every active
// lane of a packet runs the same double-precision kernel (quadrics::intersect_clipped_lane,
// with the cell's padded box precomputed in GeometryData) on the same
// float inputs, so single rays, packets and streams give bit-identical hits whatever the
// packet width Embree chooses.
#include <cmath>
#include <limits>

#include "geometry_data.hpp"
#include "quadric_core/intersect.hpp"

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

void write_candidate(RTCHitN* h, unsigned N, unsigned i, const quadrics::QuadricHit& hit,
                     unsigned prim_id, unsigned geom_id, const RTCIntersectContext* context) {
  // The gradient in the normalized frame points the same way as in input coordinates (the
  // map is a positive uniform scale). Normalized in double so float never under/overflows.
  const auto& g = hit.gradient;
  const double len = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
  const double inv = len > 0 ? 1.0 / len : 0.0;
  RTCHitN_Ng_x(h, N, i) = float(g[0] * inv);
  RTCHitN_Ng_y(h, N, i) = float(g[1] * inv);
  RTCHitN_Ng_z(h, N, i) = float(g[2] * inv);
  RTCHitN_u(h, N, i) = float(hit.u);
  RTCHitN_v(h, N, i) = float(hit.v);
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
// model's normalized frame (t is unchanged by the uniform map), which lanes still look for a
// hit in this cell (a bit mask) and from which t on, and the candidate each one offers to the
// filters. Only active lanes are ever read or written (Embree often calls with a few valid
// lanes of 16), and nothing is zero-filled: this lives on the stack of every callback call.
struct Lanes {
  alignas(64) double ox[kMaxPacket], oy[kMaxPacket], oz[kMaxPacket];
  alignas(64) double dx[kMaxPacket], dy[kMaxPacket], dz[kMaxPacket];
  alignas(64) double tnear[kMaxPacket], tfar[kMaxPacket];
  unsigned pending = 0;  // bit i: lane i still looks for a hit
  union {                // written by the kernel before it is read; no zero-fill
    quadrics::QuadricHit hit[kMaxPacket];
  };
  int offered[kMaxPacket];  // filter valid mask: -1 offered (and accepted), 0 not
  float saved_tfar[kMaxPacket];
  HitBuffer candidates;

  Lanes() {}

  void load(const GeometryData& g, RTCRayN* rays, unsigned N, const int* valid) {
    const auto& off = g.transform.offset;
    const double s = g.inv_scale;
    pending = 0;
    for (unsigned i = 0; i < N; ++i)
      if (valid[i] != 0 && (RTCRayN_mask(rays, N, i) & g.mask) != 0) pending |= 1u << i;
    for_each_lane(pending, [&](unsigned i) {
      ox[i] = (double(RTCRayN_org_x(rays, N, i)) - off[0]) * s;
      oy[i] = (double(RTCRayN_org_y(rays, N, i)) - off[1]) * s;
      oz[i] = (double(RTCRayN_org_z(rays, N, i)) - off[2]) * s;
      dx[i] = double(RTCRayN_dir_x(rays, N, i)) * s;
      dy[i] = double(RTCRayN_dir_y(rays, N, i)) * s;
      dz[i] = double(RTCRayN_dir_z(rays, N, i)) * s;
      tnear[i] = RTCRayN_tnear(rays, N, i);
      tfar[i] = RTCRayN_tfar(rays, N, i);
    });
  }

  // Runs the kernel on the pending lanes (a lane that misses stops pending), then offers their
  // hits to the filters. Returns whether any lane has a candidate; its t is the ray's tfar
  // while the filters look at it (Embree's convention).
  bool offer(const quadrics::PaddedBox& box, const quadrics::LeafCell& cell, RTCRayN* rays,
             unsigned N, unsigned prim_id, unsigned geom_id, const RTCIntersectContext* context) {
    for_each_lane(pending, [&](unsigned i) {
      if (!quadrics::intersect_clipped_lane(box, cell, ox[i], oy[i], oz[i], dx[i], dy[i], dz[i],
                                            tnear[i], tfar[i], hit[i]))
        pending &= ~(1u << i);
    });
    if (pending == 0) return false;
    for (unsigned i = 0; i < N; ++i) offered[i] = 0;
    for_each_lane(pending, [&](unsigned i) {
      write_candidate(candidates.get(), N, i, hit[i], prim_id, geom_id, context);
      offered[i] = -1;
      float& ray_tfar = RTCRayN_tfar(rays, N, i);
      saved_tfar[i] = ray_tfar;
      ray_tfar = float(hit[i].t);  // <= the old tfar: a float >= hit t
    });
    return true;
  }

  // A rejected lane gets its tfar back and looks past the rejected root next round. The gap
  // (1e-7 of the cell's diagonal along the ray) is far above the kernel's rounding, so the
  // same root is never offered twice; two roots closer than that are one grazing contact.
  void reject(const quadrics::LeafCell& cell, RTCRayN* rays, unsigned N, unsigned i) {
    RTCRayN_tfar(rays, N, i) = saved_tfar[i];
    const double speed = std::sqrt(dx[i] * dx[i] + dy[i] * dy[i] + dz[i] * dz[i]);
    const double gap = 1e-7 * cell.box.diagonal() / speed;
    tnear[i] = std::max(hit[i].t + gap,
                        std::nextafter(hit[i].t, std::numeric_limits<double>::infinity()));
  }
};

// Returns whether any lane accepted a hit.
bool intersect_lanes(const RTCIntersectFunctionNArguments* args, RTCRayN* rays, RTCHitN* hits,
                     unsigned N, const int* valid) {
  const GeometryData& g = data_of(args->geometryUserPtr);
  const quadrics::LeafCell& cell = g.cells[args->primID];
  const quadrics::PaddedBox& box = g.padded_boxes[args->primID];
  Lanes lanes;
  lanes.load(g, rays, N, valid);
  bool accepted = false;
  while (lanes.offer(box, cell, rays, N, args->primID, args->geomID, args->context)) {
    RTCFilterFunctionNArguments filter{lanes.offered, args->geometryUserPtr, args->context, rays,
                                       lanes.candidates.get(), N};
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
  const quadrics::LeafCell& cell = g.cells[args->primID];
  const quadrics::PaddedBox& box = g.padded_boxes[args->primID];
  Lanes lanes;
  lanes.load(g, rays, N, valid);
  while (lanes.offer(box, cell, rays, N, args->primID, args->geomID, args->context)) {
    RTCFilterFunctionNArguments filter{lanes.offered, args->geometryUserPtr, args->context, rays,
                                       lanes.candidates.get(), N};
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
  const double s = g.transform.scale;
  const auto& off = g.transform.offset;
  // Pad by a small fraction of the cell (far above the roots' rounding) so Embree's float
  // culling never drops a hit the kernel would report.
  const double pad = 1e-6 * g.cells[args->primID].box.diagonal() * s;
  float lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = round_down(box.lo[a] * s + off[a] - pad);
    hi[a] = round_up(box.hi[a] * s + off[a] + pad);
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
