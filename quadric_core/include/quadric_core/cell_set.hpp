#pragma once
#include <cstddef>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "quadric_core/clipped_quadric.hpp"
#include "quadric_core/model_transform.hpp"

namespace quadrics::core {

struct Model;

// The cells one model contributes to a render: a cut of its tree in primID order, the model's
// transform, and each cell's padded box (what the ray kernel tests). Immutable after
// construction and shared through std::shared_ptr<const CellSet> by everything that reads the
// cells at render time (the Embree plugin's callbacks through the geometry's user pointer, the
// kD-tree tracer, the normal blender, the renderer's scene), so they exist once in memory.
class CellSet {
 public:
  // Keeps the non-empty cells, in order.
  CellSet(std::vector<LeafCell> cells, const ModelTransform& transform);
  // Model::cells(error_fraction) of `model`.
  static std::shared_ptr<const CellSet> cut(const Model& model,
                                            std::optional<double> error_fraction = std::nullopt);

  std::size_t size() const { return cells_.size(); }
  bool empty() const { return cells_.empty(); }
  const LeafCell& operator[](std::size_t i) const { return cells_[i]; }
  std::span<const LeafCell> cells() const { return cells_; }
  // padded_box(cells()[i].surface.box), precomputed.
  std::span<const Box3> padded_boxes() const { return padded_boxes_; }
  const ModelTransform& transform() const { return transform_; }
  // Union of the cells' boxes, in input coordinates (empty when there are no cells).
  Box3 input_bounds() const;
  // Bytes of the cells and their padded boxes.
  std::size_t memory_bytes() const;

 private:
  std::vector<LeafCell> cells_;
  std::vector<Box3> padded_boxes_;
  ModelTransform transform_;
};

}  // namespace quadrics::core
