#include "quadric_core/cell_set.hpp"

#include <algorithm>

#include "quadric_core/empty_fill.hpp"
#include "quadric_core/intersect.hpp"
#include "quadric_core/model.hpp"

namespace quadrics::core {

CellSet::CellSet(std::vector<LeafCell> cells, const ModelTransform& transform, bool blend,
                 double margin)
    : cells_(std::move(cells)), transform_(transform) {
  std::erase_if(cells_, [](const LeafCell& c) { return c.surface.kind == CellKind::Empty; });
  cells_.shrink_to_fit();
  padded_boxes_.reserve(cells_.size());
  for (const LeafCell& c : cells_) padded_boxes_.push_back(padded_box(c.surface.box));
  if (blend) blend_ = std::make_shared<const Blend>(cells_, margin);
}

std::optional<QuadricHit> CellSet::intersect(std::uint32_t k, const Ray& ray, double tnear,
                                             double tfar) const {
  const LaneRay<double> r{ray.origin[0],    ray.origin[1],    ray.origin[2], ray.direction[0],
                          ray.direction[1], ray.direction[2], tnear,         tfar};
  LaneHit<double> h;
  if (!intersect(k, r, h)) return std::nullopt;
  return QuadricHit{h.t, {h.gx, h.gy, h.gz}, h.u, h.v};
}

double CellSet::value(std::uint32_t k, const Vec3& p) const {
  return blend_ ? blend_->value(cells_, k, p) : cells_[k].surface.eval(p);
}

Vec3 CellSet::gradient(std::uint32_t k, const Vec3& p) const {
  return blend_ ? blend_->gradient(cells_, k, p) : cells_[k].surface.gradient(p);
}

std::shared_ptr<const CellSet> CellSet::cut(const Model& model,
                                            std::optional<double> error_fraction, bool blend,
                                            double margin) {
  std::vector<LeafCell> cells = model.cells(error_fraction);
  if (blend && !model.nodes.empty()) {
    const std::vector<LeafCell> fillers =
        filler_cells(cells, model.empty_leaves(error_fraction), model.root_box());
    cells.insert(cells.end(), fillers.begin(), fillers.end());
  }
  return std::make_shared<const CellSet>(std::move(cells), model.transform, blend, margin);
}

Box3 CellSet::input_bounds() const {
  Box3 b;
  for (const LeafCell& c : cells_)
    if (c.surface.kind != CellKind::Filler) b.extend(transform_.to_input(c.surface.box));
  return b;
}

std::size_t CellSet::memory_bytes() const {
  return sizeof(*this) + cells_.capacity() * sizeof(LeafCell) +
         padded_boxes_.capacity() * sizeof(Box3) + (blend_ ? blend_->memory_bytes() : 0);
}

}  // namespace quadrics::core
