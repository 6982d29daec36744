#pragma once
#include <cstdint>

#include "quadric_core/box.hpp"
#include "quadric_core/quadric.hpp"

namespace quadrics {

// One node of the reconstruction kD-tree. Every node, inner or leaf, keeps its own fit and
// that fit's error, so a coarser model is a cut of the tree, with no refitting.
struct TreeNode {
  Box3 box;
  LocalFrame frame;
  Quadric quadric;
  CellKind kind = CellKind::Empty;
  // Max Taubin distance of the node's points to its quadric, in normalized model units
  // (not a fraction of the diagonal). 0 for empty nodes.
  double error = 0;
  std::uint32_t point_count = 0;  // points inside the box (not the support)
  // Index of the first child; the second is first_child + 1. 0 means leaf (the root is node 0
  // and nobody's child).
  std::uint32_t first_child = 0;
  std::uint8_t split_axis = 0;
  std::uint8_t depth = 0;
  std::uint16_t reserved = 0;
  double split = 0;  // split plane position along split_axis

  bool is_leaf() const { return first_child == 0; }
};

}  // namespace quadrics
