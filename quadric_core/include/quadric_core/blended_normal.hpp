#pragma once
// Shading normals that are continuous across the faces between clipped pieces.
//
// Each cell's quadric is fitted on its own, so the gradient jumps where a ray crosses from one
// cell's surface to its neighbour's: renders show the cell grid as facets. The blended normal
// at a point p is a partition-of-unity mix of the unit gradients of every cell near p:
//   n(p) = normalize( sum_j w_j(p) c_j(p) grad F_j(p) / |grad F_j(p)| ),
// where w_j is 1 inside cell j deeper than its margin, 1/2 on its faces and 0 at a margin
// outside (a smoothstep per axis, multiplied over the axes), and c_j = 1 / (1 + (d_j / m_j)^2)
// fades cells whose surface is far from p (d_j = |F_j| / |grad F_j|, the first-order distance;
// m_j the cell's margin). Both factors depend only on p and j, so the normal seen from either
// side of a shared face is the same: continuous shading. Inside a cell, farther than a margin
// from every face, it is exactly the cell's own normal. It changes shading only: hits, t and
// the geometric normal stay the clipped quadric's.
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "quadric_core/cell_set.hpp"

namespace quadrics::core {

class NormalBlender {
 public:
  // Shares `cells` (normalized frame; not copied). `margin_fraction`: each cell's margin as a
  // fraction of its smallest extent.
  explicit NormalBlender(std::shared_ptr<const CellSet> cells, double margin_fraction = 0.25);

  // Unit blended normal at p (normalized coordinates) on cell `cell`'s surface, oriented like
  // that cell's gradient. Falls back to the cell's own gradient where the blend cancels.
  Vec3 normal(std::uint32_t cell, const Vec3& p) const;

  // Cells whose margin-grown box meets `cell`'s (the only ones that can weigh on its points),
  // not including `cell` itself.
  std::span<const std::uint32_t> neighbors(std::uint32_t cell) const;

  // Bytes of the blender's own arrays (margins and neighbour lists; the cells are shared).
  std::size_t memory_bytes() const;

 private:
  std::shared_ptr<const CellSet> cells_;
  std::vector<double> margin_;        // per cell, normalized units
  std::vector<std::uint32_t> first_;  // CSR: neighbors of i are ids_[first_[i] .. first_[i+1])
  std::vector<std::uint32_t> ids_;
};

}  // namespace quadrics::core
