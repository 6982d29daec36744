#pragma once
// Whether a cut has any surface at all: a model cut to functions that keep one sign over their
// cells (e.g. `reconstruct --max-depth 0` of a shape no single quadric fits) renders blank and
// meshes to nothing, which the CLI reports instead of writing empty output silently.
#include <span>

#include "quadric_core/clipped_quadric.hpp"
#include "quadric_core/model.hpp"

namespace quadrics::core {

// True when the quadric is zero somewhere in its box: its exact range over the box (corners,
// and the critical points inside the box, its faces and its edges) holds 0.
bool has_zero_in_box(const ClippedQuadric& q);

// True when some cell's quadric has a zero in its box.
bool any_cell_has_surface(std::span<const LeafCell> cells);

}  // namespace quadrics::core
