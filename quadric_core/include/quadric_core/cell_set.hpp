#pragma once
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "quadric_core/blend.hpp"
#include "quadric_core/clipped_quadric.hpp"
#include "quadric_core/intersect.hpp"
#include "quadric_core/model_transform.hpp"

namespace quadrics::core {

struct Model;

// The cells one model contributes to a render: a cut of its tree in primID order, the model's
// transform, each cell's padded box (what the clipped kernel tests) and, unless the set is made
// with `blend = false`, the Blend that joins the cells into one continuous surface. Every
// consumer traces and evaluates the surface through intersect / value / gradient below, so the
// blended and the raw clipped surfaces are one switch away everywhere. Immutable after
// construction and shared through std::shared_ptr<const CellSet> by everything that reads the
// cells at render time (the Embree plugin's callbacks through the geometry's user pointer, the
// kD-tree tracer, the normal blender, the renderer's scene), so they exist once in memory.
class CellSet {
 public:
  // Keeps the non-empty cells, in order. `blend`: one continuous surface (Blend), or each
  // cell's quadric clipped to its box (the thesis's surface, for comparison).
  // `margin`: the blend's margin fraction (Blend::kMarginFraction by default).
  CellSet(std::vector<LeafCell> cells, const ModelTransform& transform, bool blend = true,
          double margin = Blend::kMarginFraction);
  // Model::cells(error_fraction) of `model`; blended, followed by a filler cell per empty leaf of
  // the cut (empty_fill.hpp), so that f is defined on the whole root box.
  static std::shared_ptr<const CellSet> cut(const Model& model,
                                            std::optional<double> error_fraction = std::nullopt,
                                            bool blend = true,
                                            double margin = Blend::kMarginFraction);

  // The surface's nearest hit in cell k's box with t in [ray.tnear, ray.tfar] (normalized
  // frame): Blend::intersect, or the clipped kernel on the padded box.
  bool intersect(std::uint32_t k, const LaneRay<double>& ray, LaneHit<double>& hit) const {
    if (blend_) return blend_->intersect(cells_, k, ray, hit);
    return intersect_lanes(padded_boxes_[k], cells_[k].surface, ray, hit);
  }
  // A blended set's hit in one of its regions (Blend::intersect_region: the plugin's
  // primitives); with `tested`, for a ray that region_may_hit8 has passed (the plugin's
  // packets): the first test is not repeated.
  bool intersect_region(std::uint32_t region, const LaneRay<double>& ray, LaneHit<double>& hit,
                        bool tested = false) const {
    return tested ? blend_->intersect_region_tested(cells_, region, ray, hit)
                  : blend_->intersect_region(cells_, region, ray, hit);
  }
  std::optional<QuadricHit> intersect(std::uint32_t k, const Ray& ray, double tnear,
                                      double tfar) const;
  // The surface's function at p in cell k's box (its sign: inside < 0 < outside) and its
  // gradient: the blend's numerator and grad f, or the cell's own F and grad F.
  double value(std::uint32_t k, const Vec3& p) const;
  Vec3 gradient(std::uint32_t k, const Vec3& p) const;
  // Null for a clipped (unblended) set.
  const Blend* blend() const { return blend_.get(); }

  std::size_t size() const { return cells_.size(); }
  bool empty() const { return cells_.empty(); }
  const LeafCell& operator[](std::size_t i) const { return cells_[i]; }
  std::span<const LeafCell> cells() const { return cells_; }
  // padded_box(cells()[i].surface.box), precomputed.
  std::span<const Box3> padded_boxes() const { return padded_boxes_; }
  const ModelTransform& transform() const { return transform_; }
  // Union of the fitted cells' boxes (not the fillers': they hold no data), in input
  // coordinates (empty when there are none). The blended surface stays inside it but for caps
  // where it meets empty space, at most a margin beyond it.
  Box3 input_bounds() const;
  // Bytes of the cells and their padded boxes.
  std::size_t memory_bytes() const;

 private:
  std::vector<LeafCell> cells_;
  std::vector<Box3> padded_boxes_;
  ModelTransform transform_;
  std::shared_ptr<const Blend> blend_;
};

}  // namespace quadrics::core
