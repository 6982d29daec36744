#pragma once
// Internal: what the Embree callbacks read, and the callbacks themselves.
#include <embree3/rtcore.h>

#include <vector>

#include "quadric_core/intersect.hpp"
#include "quadric_core/intersect_packet.hpp"
#include "quadric_core/leaf_cell.hpp"
#include "quadric_core/model.hpp"

namespace embree_quadrics {

struct GeometryData {
  std::vector<quadrics::LeafCell> cells;  // non-empty cells, primID order, normalized frame
  // quadrics::padded_box(cells[i].box), precomputed: the kernel's first (and, for most calls,
  // only) test, without the per-call tolerance computation.
  std::vector<quadrics::PaddedBox> padded_boxes;
  // Per cell, a box (normalized frame) holding every hit the kernel can return: where the
  // quadric may vanish in the padded box (see surface_box). What the bounds callback reports.
  std::vector<quadrics::Box3> surface_boxes;
  quadrics::ModelTransform transform;     // normalized -> input
  double inv_scale = 1.0;                 // 1 / transform.scale
  unsigned mask = 0xFFFFFFFFu;            // geometry mask, tested by the callbacks
  // The packet kernel for this CPU's widest vectors, chosen once when the geometry is made.
  quadrics::PacketKernelFn packet_kernel = quadrics::best_packet_kernel().intersect;
};

namespace callbacks {
void bounds(const RTCBoundsFunctionArguments* args);
void intersect(const RTCIntersectFunctionNArguments* args);
void occluded(const RTCOccludedFunctionNArguments* args);
}  // namespace callbacks

}  // namespace embree_quadrics
