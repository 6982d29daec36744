#include "quadric_core/intersect_packet.hpp"

#include <stdexcept>
#include <string>

namespace quadrics::core {

// One declaration per intersect_packet_<isa>.cpp.
namespace packet_isa {
#define QUADRICS_DECLARE_PACKET_KERNEL(isa)                                                   \
  namespace isa {                                                                             \
  unsigned intersect_packet8(const Box3&, const ClippedQuadric&, const RayPacket8&, unsigned, \
                             HitPacket8&);                                                    \
  unsigned region_may_hit8(const Blend&, const LeafCell*, std::uint32_t, const RayPacket8&,   \
                           unsigned);                                                         \
  }
QUADRICS_DECLARE_PACKET_KERNEL(baseline)
QUADRICS_DECLARE_PACKET_KERNEL(avx2)
QUADRICS_DECLARE_PACKET_KERNEL(avx512)
#undef QUADRICS_DECLARE_PACKET_KERNEL
}  // namespace packet_isa

std::vector<PacketKernel> packet_kernels() {
  std::vector<PacketKernel> kernels{
      {"baseline", packet_isa::baseline::intersect_packet8, packet_isa::baseline::region_may_hit8}};
  // Exactly the instruction sets each kernel is compiled with (quadric_core/CMakeLists.txt).
  // __builtin_cpu_supports reports what the CPU and the OS both allow.
  if (__builtin_cpu_supports("avx2"))
    kernels.push_back(
        {"avx2", packet_isa::avx2::intersect_packet8, packet_isa::avx2::region_may_hit8});
  if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
      __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512bw"))
    kernels.push_back(
        {"avx512", packet_isa::avx512::intersect_packet8, packet_isa::avx512::region_may_hit8});
  return kernels;
}

PacketKernel best_packet_kernel() { return packet_kernels().back(); }

PacketKernel packet_kernel(const std::string& name) {
  for (const PacketKernel& k : packet_kernels())
    if (name == k.name) return k;
  throw std::runtime_error("packet kernel '" + name + "' is not available on this CPU");
}

}  // namespace quadrics::core
