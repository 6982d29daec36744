#pragma once
// The intersection kernel on eight rays at once, for packet tracers (the Embree callbacks).
#include <string>
#include <vector>

#include "quadric_core/blend.hpp"
#include "quadric_core/intersect.hpp"

namespace quadrics::core {

// Eight rays, structure of arrays, in model normalized coordinates. Every lane holds numbers
// (inactive lanes too: they are computed and discarded, never reported).
struct RayPacket8 {
  alignas(64) double ox[8], oy[8], oz[8], dx[8], dy[8], dz[8], tnear[8], tfar[8];
};

// The hits of a RayPacket8, lane by lane, as QuadricHit. Lanes that did not hit hold
// unspecified values.
struct HitPacket8 {
  alignas(64) double t[8], gx[8], gy[8], gz[8], u[8], v[8];
};

// intersect_lanes on the lanes of `rays` whose bit is set in `active` (bit i = lane i).
// Returns the bit mask of the active lanes that hit; their hits are bit-identical to
// intersect_ray on the same ray. There is one such function per instruction set
// (baseline x86-64, AVX2, AVX-512), each the same template compiled for its registers.
using PacketKernelFn = unsigned (*)(const Box3& box, const ClippedQuadric& cell,
                                    const RayPacket8& rays, unsigned active, HitPacket8& hits);

// region_may_hit on the lanes of `rays` whose bit is set in `active`: the bit mask of those on
// which the blended surface may vanish in the blend's region `region` (the others certainly
// miss it), bit-identical to region_may_hit<double> on each lane. One per instruction set.
using RegionMayHitFn = unsigned (*)(const Blend& blend, const LeafCell* cells, std::uint32_t region,
                                    const RayPacket8& rays, unsigned active);

struct PacketKernel {
  const char* name;  // "baseline", "avx2" or "avx512"
  PacketKernelFn intersect;
  RegionMayHitFn region_may_hit;
};

// The kernels this CPU can run, narrowest first (baseline is always there).
std::vector<PacketKernel> packet_kernels();
// The widest of them: what the Embree callbacks use.
PacketKernel best_packet_kernel();
// The kernel of that name; throws std::runtime_error when the CPU cannot run it.
PacketKernel packet_kernel(const std::string& name);

}  // namespace quadrics::core
