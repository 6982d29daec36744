#include "quadric_core/cell_set.hpp"

#include <algorithm>

#include "quadric_core/intersect.hpp"
#include "quadric_core/model.hpp"

namespace quadrics::core {

CellSet::CellSet(std::vector<LeafCell> cells, const ModelTransform& transform)
    : cells_(std::move(cells)), transform_(transform) {
  std::erase_if(cells_, [](const LeafCell& c) { return c.surface.kind == CellKind::Empty; });
  cells_.shrink_to_fit();
  padded_boxes_.reserve(cells_.size());
  for (const LeafCell& c : cells_) padded_boxes_.push_back(padded_box(c.surface.box));
}

std::shared_ptr<const CellSet> CellSet::cut(const Model& model,
                                            std::optional<double> error_fraction) {
  return std::make_shared<const CellSet>(model.cells(error_fraction), model.transform);
}

Box3 CellSet::input_bounds() const {
  Box3 b;
  for (const LeafCell& c : cells_) b.extend(transform_.to_input(c.surface.box));
  return b;
}

std::size_t CellSet::memory_bytes() const {
  return sizeof(*this) + cells_.capacity() * sizeof(LeafCell) +
         padded_boxes_.capacity() * sizeof(Box3);
}

}  // namespace quadrics::core
