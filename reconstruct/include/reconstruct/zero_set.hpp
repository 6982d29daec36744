#pragma once
// Points of a fitted quadric's zero set inside a box: where the surface a cell would show is,
// so it can be checked against the points it was fitted to (the two-sided error).
#include <vector>

#include "quadric_core/clipped_quadric.hpp"

namespace quadrics::reconstruction {

// The roots of F on `lines` x `lines` axis-parallel lines through the box, along each of the
// three axes (lines at the centres of a regular grid over the box's faces): a sampling of the
// zero set whose density is about lines^2 per face area in every orientation of the surface.
// Exact roots of the quadratic along each line; appended to `out` in a fixed order.
void sample_zero_set(const core::ClippedQuadric& q, const Box3& box, int lines,
                     std::vector<Vec3>& out);

}  // namespace quadrics::reconstruction
