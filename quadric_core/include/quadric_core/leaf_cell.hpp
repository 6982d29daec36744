#pragma once
#include <cstdint>

#include "quadric_core/box.hpp"
#include "quadric_core/quadric.hpp"

namespace quadrics {

// A clipped quadric: the zero set of `quadric` (in `frame`'s local coordinates) restricted
// to `box` (model normalized coordinates). This is the unit the renderer and the Embree
// plugin consume directly; an array of these is stored verbatim in the .qsm file.
struct LeafCell {
  Box3 box;
  LocalFrame frame;
  Quadric quadric;
  CellKind kind = CellKind::Empty;
  std::uint32_t node = 0;  // index of the tree node this cell was cut from
};

}  // namespace quadrics
