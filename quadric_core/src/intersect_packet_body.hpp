#pragma once
// The packet kernel's body, compiled once per instruction set by intersect_packet_<isa>.cpp,
// each with its own -m flags, QUADRICS_PACKET_ISA naming the namespace it lives in and
// QUADRICS_PACKET_LANE the vector type that fills one register. Only the two kernels below are
// defined with external linkage: everything they call is always inlined (or a trivial accessor
// of Blend's arrays, which the optimizer inlines), so no function compiled for one instruction set
// can be picked by the linker for another (the test PacketKernelObjects checks the objects'
// symbols).
#include <cstring>

#include "quadric_core/intersect_packet.hpp"

namespace quadrics::core::packet_isa::QUADRICS_PACKET_ISA {

// The widest vector of doubles the instruction set has registers for.
using Lane = QUADRICS_PACKET_LANE;
constexpr int kWidth = lanes::width<Lane>;
static_assert(8 % kWidth == 0);

[[gnu::always_inline]] inline Lane load(const double* p) {
  Lane v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

[[gnu::always_inline]] inline void store(double* p, const Lane& v) { std::memcpy(p, &v, sizeof v); }

// Lanes [k, k + kWidth) of the packet; returns the bits (from bit 0) of those that hit.
[[gnu::always_inline]] inline unsigned intersect_chunk(const Box3& box, const ClippedQuadric& cell,
                                                       const RayPacket8& rays, int k,
                                                       unsigned active, HitPacket8& hits) {
  const LaneRay<Lane> ray{load(rays.ox + k),    load(rays.oy + k),  load(rays.oz + k),
                          load(rays.dx + k),    load(rays.dy + k),  load(rays.dz + k),
                          load(rays.tnear + k), load(rays.tfar + k)};
  Lane t0, t1;
  const auto live = clip_to_padded_box(box, ray, t0, t1) & lanes::from_bits<Lane>(active);
  if (!lanes::any(live)) return 0;
  LaneHit<Lane> hit{};  // written by the kernel when `found` is not 0
  const unsigned found = lanes::bits(intersect_quadric_on_span(cell, ray, t0, t1, live, hit));
  if (found == 0) return 0;
  store(hits.t + k, hit.t);
  store(hits.gx + k, hit.gx), store(hits.gy + k, hit.gy), store(hits.gz + k, hit.gz);
  store(hits.u + k, hit.u), store(hits.v + k, hit.v);
  return found;
}

unsigned region_may_hit8(const Blend& blend, const LeafCell* cells, std::uint32_t region,
                         const RayPacket8& rays, unsigned active) {
  constexpr unsigned chunk_mask = (1u << kWidth) - 1;
  unsigned may = 0;
  for (int c = 0; c < 8; c += kWidth) {
    const unsigned a = (active >> c) & chunk_mask;
    if (a == 0) continue;
    const LaneRay<Lane> ray{load(rays.ox + c),    load(rays.oy + c),  load(rays.oz + c),
                            load(rays.dx + c),    load(rays.dy + c),  load(rays.dz + c),
                            load(rays.tnear + c), load(rays.tfar + c)};
    Lane t0, t1;
    may |= lanes::bits(region_may_hit(blend, cells, region, ray, lanes::from_bits<Lane>(a), t0, t1))
           << c;
  }
  return may;
}

unsigned intersect_packet8(const Box3& box, const ClippedQuadric& cell, const RayPacket8& rays,
                           unsigned active, HitPacket8& hits) {
  constexpr unsigned chunk_mask = (1u << kWidth) - 1;
  unsigned found = 0;
  for (int k = 0; k < 8; k += kWidth) {
    const unsigned a = (active >> k) & chunk_mask;
    if (a != 0) found |= intersect_chunk(box, cell, rays, k, a, hits) << k;
  }
  return found;
}

}  // namespace quadrics::core::packet_isa::QUADRICS_PACKET_ISA
