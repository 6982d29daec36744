#pragma once
// The blended surface's polygonizer (private to quadrics_mesh; polygonize.hpp documents it).
#include "io/triangle_mesh.hpp"
#include "mesh/polygonize.hpp"
#include "quadric_core/cell_set.hpp"

namespace quadrics::mesh::detail {

// Marching tetrahedra of the blended f of `set` (set.blend() must not be null) on one grid over
// `root`, mapped to input coordinates by set.transform(). Uses options.resolution only.
io::TriangleMesh polygonize_blended(const core::CellSet& set, const Box3& root,
                                    const PolygonizeOptions& options);

}  // namespace quadrics::mesh::detail
