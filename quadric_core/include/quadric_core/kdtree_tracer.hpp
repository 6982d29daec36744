#pragma once
// The reference tracer (the thesis's own method): walks the reconstruction's kD-tree front to
// back and runs the clipped-quadric kernel (intersect_ray) in each cell of the cut. It is the
// correctness reference for the Embree plugin and its performance baseline; it lives beside the
// kernel, as pbrt's kD-tree aggregate beside its BVH, and the renderer adapts it to scenes.
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "quadric_core/cell_set.hpp"
#include "quadric_core/model.hpp"
#include "quadric_core/vecmath.hpp"

namespace quadrics::core {

// A hit in the model's input coordinates.
struct TracerHit {
  double t = 0;                // ray parameter (same in input and normalized coordinates)
  std::uint32_t cell = 0;      // index into KdTreeTracer::cells() (= the Embree primID)
  Vec3 normal = Vec3::Zero();  // unit gradient of F, input frame, not flipped
  double u = 0, v = 0;         // as quadrics::core::QuadricHit
};

// Scalar kD-tree tracer. Self-contained after construction (a compact node array built from
// the model's tree, and the shared cells of the cut), immutable, safe to share between threads.
class KdTreeTracer {
 public:
  // Traces `cells`, a cut of `model` (CellSet::cut(model, level)); cell indices are the
  // primIDs of an embree_quadrics::QuadricGeometry on the same CellSet. Throws
  // std::runtime_error if the tree is malformed or the cells are not a cut of it.
  KdTreeTracer(const Model& model, std::shared_ptr<const CellSet> cells);
  // The model cut at `error_level` (a fraction of the diagonal, Model::cells), or its finest
  // leaves when no level is given.
  explicit KdTreeTracer(const Model& model, std::optional<double> error_level = std::nullopt);

  // Nearest hit with t in [tnear, tfar]; `ray` in input coordinates.
  std::optional<TracerHit> intersect(const Ray& ray, double tnear, double tfar) const;
  // Whether any hit with t in [tnear, tfar] exists (stops at the first one found).
  bool occluded(const Ray& ray, double tnear, double tfar) const;

  const CellSet& cells() const { return *cells_; }
  const ModelTransform& transform() const { return cells_->transform(); }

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
  std::shared_ptr<const CellSet> cells_;
  Box3 root_box_;
};

}  // namespace quadrics::core
