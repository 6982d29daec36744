#pragma once
// Internal: what the Embree callbacks read, and the callbacks themselves.
#include <embree3/rtcore.h>

#include <cstdint>
#include <memory>
#include <vector>

#include "quadric_core/cell_set.hpp"
#include "quadric_core/intersect.hpp"
#include "quadric_core/intersect_packet.hpp"

namespace embree_quadrics {

// The geometry's user data. The cells are the application's (shared, never copied); the
// callbacks read them through the raw pointers below, taken once from the CellSet.
struct GeometryData {
  std::shared_ptr<const quadrics::core::CellSet> cell_set;
  // Where the geometry is placed: object space = normalized * scale + offset (the cell set's own
  // transform, its input coordinates, unless the application gave another).
  quadrics::core::ModelTransform transform;
  const quadrics::core::LeafCell* cells = nullptr;  // cell_set's cells, normalized frame
  // cell_set's padded boxes: the kernel's first (and, for most calls, only) test.
  const quadrics::Box3* padded_boxes = nullptr;
  // Per primitive, a box (normalized frame) holding every hit the kernel can return: where the
  // surface may vanish in the cell's padded box, or, on a blended set, in the blend's region
  // (see surface_box in quadric_geometry.cpp). What the bounds callback reports.
  std::vector<quadrics::Box3> surface_boxes;
  // A blended set's primitives are the blend's regions where the surface may lie (the rest are
  // not handed to Embree): primID -> region. Unused for a clipped set (primID = cell).
  std::vector<std::uint32_t> regions;
  unsigned mask = 0xFFFFFFFFu;  // geometry mask, tested by the callbacks
  // The packet kernel for this CPU's widest vectors, chosen once when the geometry is made.
  quadrics::core::PacketKernelFn packet_kernel = quadrics::core::best_packet_kernel().intersect;
  quadrics::core::RegionMayHitFn region_may_hit =
      quadrics::core::best_packet_kernel().region_may_hit;
};

// The cell a primitive's hits belong to (their primID).
inline unsigned cell_of(const GeometryData& g, unsigned prim) {
  const quadrics::core::Blend* blend = g.cell_set->blend();
  return blend ? blend->region(g.regions[prim]).cell : prim;
}

namespace callbacks {
void bounds(const RTCBoundsFunctionArguments* args);
void intersect(const RTCIntersectFunctionNArguments* args);
void occluded(const RTCOccludedFunctionNArguments* args);
}  // namespace callbacks

}  // namespace embree_quadrics
