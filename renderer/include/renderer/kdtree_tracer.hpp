#pragma once
// The reference tracer (the thesis's own method): walks the reconstruction's kD-tree front to
// back and runs the clipped-quadric kernel (quadrics::intersect_clipped) in each cell of the
// cut. It is the correctness reference for the Embree plugin and its performance baseline.
#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "quadric_core/leaf_cell.hpp"
#include "quadric_core/model.hpp"
#include "quadric_core/ray.hpp"

namespace quadrics {

// A hit in the model's input coordinates.
struct TracerHit {
  double t = 0;               // ray parameter (same in input and normalized coordinates)
  std::uint32_t cell = 0;     // index into KdTreeTracer::cells() (= the Embree primID)
  std::array<double, 3> normal{0, 0, 0};  // unit gradient of F, input frame, not flipped
  double u = 0, v = 0;        // as quadrics::QuadricHit
};

// Scalar kD-tree tracer. Self-contained after construction (copies what it needs from the
// model: a compact node array and the cells of the cut), immutable, safe to share between
// threads.
class KdTreeTracer {
 public:
  // The model cut at `error_level` (fraction of the diagonal, quadrics::cut_leaves: stop at
  // nodes whose error <= level * diagonal, or leaves), or its finest leaves when no level is
  // given. Cells are numbered exactly as cut_leaves (or model.leaves) returns them, so cell
  // indices equal the primIDs of an embree_quadrics::QuadricGeometry built the same way.
  // Throws std::runtime_error if the model's tree is malformed.
  explicit KdTreeTracer(const Model& model, std::optional<double> error_level = std::nullopt);

  // Nearest hit with t in [tnear, tfar]; `ray` in input coordinates.
  std::optional<TracerHit> intersect(const Ray& ray, double tnear, double tfar) const;
  // Whether any hit with t in [tnear, tfar] exists (stops at the first one found).
  bool occluded(const Ray& ray, double tnear, double tfar) const;

  const std::vector<LeafCell>& cells() const { return cells_; }
  const ModelTransform& transform() const { return transform_; }

 private:
  // 16 bytes per node: traversal touches only these.
  struct Node {
    double split = 0;
    std::uint32_t index = 0;  // inner: first child; cell: index into cells_
    std::uint32_t kind = 0;   // 0, 1, 2: inner node split on that axis; kCell; kNothing
  };
  static constexpr std::uint32_t kCell = 3;
  static constexpr std::uint32_t kNothing = 4;

  template <bool kAnyHit>
  std::optional<TracerHit> trace(const Ray& ray, double tnear, double tfar) const;

  std::vector<Node> nodes_;
  std::vector<LeafCell> cells_;
  ModelTransform transform_;
  double inv_scale_ = 1;
  Box3 root_box_;
};

}  // namespace quadrics
