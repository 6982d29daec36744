#pragma once
// One continuous implicit surface from the leaf cells: a partition of unity over their boxes.
//
//   f(p) = sum_j w_j(p) G_j(p) / sum_j w_j(p),   G_j = F_j / inv_scale_j
//
// G_j is cell j's quadric in units of the normalized frame (its local F, whose gradient is ~1 on
// its points, times the local-to-normalized length): the cells' functions are all roughly
// signed distances, so they blend on one scale. The weight w_j is a product over the axes of a
// C1 ramp (smoothstep): 1 on the cell's box shrunk by its margins (the inner box), 1/2 on its
// faces, 0 at and beyond its box grown by them (the grown box). A cell's margin on one face is
// kMarginFraction of the smallest extent, along that axis, of the cell and of every non-empty
// cell touching that face, so a big cell against several small ones (a T-junction) reaches no
// farther into them than they reach into it, and opposite ramps of a cell never overlap.
//
// Where f is defined: on every point of a non-empty cell's box (its own weight is >= 1/8 there,
// so the denominator is positive and f is C1). Empty cells have no function and no weight: in
// their boxes f is defined only within the neighbours' margins, and the surface is traced only
// inside non-empty boxes, so a sheet reaching an empty cell ends at its face (as every clipped
// quadric does today). Deep inside a cell (its core box: no other cell's weight reaches there)
// f is that cell's own quadric and is traced by the quadratic formula; elsewhere the numerator
// g = sum_j w_j G_j (whose zeros are f's) is a polynomial of degree <= 11 along a ray between
// the planes where some weight changes form, and its roots are found exactly from its Bernstein
// coefficients (see intersect).
//
// Every value is a function of the point alone: the cells covering p are summed in increasing
// index order, whichever cell asks, so f on a face shared by two cells is bit-identical from
// both sides and a ray crossing the surface at a face is hit by one of them.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "quadric_core/clipped_quadric.hpp"
#include "quadric_core/intersect.hpp"

namespace quadrics::core {

class Blend {
 public:
  static constexpr double kMarginFraction = 0.4;

  // Margins, grown, inner and core boxes and neighbour lists of `cells` (all non-empty).
  explicit Blend(std::span<const LeafCell> cells);

  // The numerator g at p (normalized frame) over the cells covering p, which must lie in cell
  // k's box (so that k's neighbour list holds every cell covering it): sign(g) = sign(f), and
  // where a single cell covers p, g is that cell's G (no weight). NaN where no cell covers p.
  double value(std::span<const LeafCell> cells, std::uint32_t k, const Vec3& p) const;
  // grad f at p (same conditions), in the normalized frame.
  Vec3 gradient(std::span<const LeafCell> cells, std::uint32_t k, const Vec3& p) const;

  // The nearest zero of f on the ray inside cell k's (closed) box with t in [tnear, tfar]:
  // hit.t, hit.g* = grad f there, hit.u, v as the clipped kernel's (the position in the box).
  // Exact: every piece where g changes sign, or whose Bernstein polygon does, is searched; a
  // sign change between two consecutive breakpoints always yields a hit.
  bool intersect(std::span<const LeafCell> cells, std::uint32_t k, const LaneRay<double>& ray,
                 LaneHit<double>& hit) const;

  // Cells whose grown box meets cell k's box (the only ones weighing on its points), ascending,
  // without k.
  std::span<const std::uint32_t> neighbors(std::uint32_t k) const;
  const Box3& grown_box(std::uint32_t k) const { return grown_[k]; }
  const Box3& inner_box(std::uint32_t k) const { return inner_[k]; }
  // Where f is cell k's own quadric: k's box minus every neighbour's grown box (a box inside
  // it; empty when the bands cover the cell).
  const Box3& core_box(std::uint32_t k) const { return core_[k]; }

  std::size_t memory_bytes() const;

 private:
  std::vector<Box3> grown_, inner_, core_;
  std::vector<std::uint32_t> first_;  // CSR: neighbours of k are ids_[first_[k] .. first_[k+1])
  std::vector<std::uint32_t> ids_;
};

}  // namespace quadrics::core
