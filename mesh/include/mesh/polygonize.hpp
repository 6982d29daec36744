#pragma once
#include <cstddef>
#include <span>

#include <optional>

#include "io/triangle_mesh.hpp"
#include "quadric_core/clipped_quadric.hpp"
#include "quadric_core/model.hpp"

namespace quadrics::mesh {

struct PolygonizeOptions {
  // Grid cells along the root box's longest axis; each leaf gets a grid of that spacing over its
  // own box (at least `min_cells_per_leaf` cells per axis, so tiny leaves still show their
  // curvature), whose outer vertices lie exactly on the leaf's faces.
  int resolution = 256;
  int min_cells_per_leaf = 2;
  int max_cells_per_leaf = 256;  // per axis, bounds the work of one huge leaf
};

// Marching tetrahedra (each grid cube split into the 6 Kuhn tetrahedra along its main diagonal,
// so the triangulation of a face is the same seen from both sides) of every cell's quadric
// inside its box. Vertices are exact roots of F on the grid edges (the edge is a ray segment:
// the ray kernel solves it), normals are grad F normalized, triangles wind counter-clockwise
// seen from outside (grad F side). Vertices with bit-identical positions are merged, also
// across cells, so a model whose neighbouring quadrics agree on shared faces is watertight.
// Coordinates stay in the cells' (normalized) frame.
io::TriangleMesh polygonize(std::span<const core::LeafCell> cells, const Box3& root,
                            const PolygonizeOptions& options = {});

// The model's cut at `error_fraction` (Model::cells), polygonized and mapped to input
// coordinates.
io::TriangleMesh polygonize_model(const core::Model& model, std::optional<double> error_fraction,
                                  const PolygonizeOptions& options = {});

struct MeshTopology {
  std::size_t vertices = 0, triangles = 0;
  std::size_t boundary_edges = 0;      // used by one triangle: 0 for a closed surface
  std::size_t non_manifold_edges = 0;  // used by three or more
  std::size_t inconsistent_edges = 0;  // two triangles traverse it in the same direction
  bool watertight() const {
    return boundary_edges == 0 && non_manifold_edges == 0 && inconsistent_edges == 0;
  }
};
MeshTopology mesh_topology(const io::TriangleMesh& mesh);

}  // namespace quadrics::mesh
