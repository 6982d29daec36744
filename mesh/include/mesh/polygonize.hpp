#pragma once
#include <cstddef>
#include <span>

#include <optional>

#include "io/triangle_mesh.hpp"
#include "quadric_core/cell_set.hpp"
#include "quadric_core/clipped_quadric.hpp"
#include "quadric_core/model.hpp"

namespace quadrics::mesh {

struct PolygonizeOptions {
  // Grid cells along the root box's longest axis: the grid spacing is the root's longest extent
  // / resolution, the same on every axis. Blended: one grid of that spacing over the root box.
  // Clipped: each leaf gets a grid of that spacing over its own box (at least
  // `min_cells_per_leaf` cells per axis, so tiny leaves still show their curvature, at most
  // `max_cells_per_leaf`), whose outer vertices lie exactly on the leaf's faces.
  int resolution = 256;
  int min_cells_per_leaf = 2;    // clipped only
  int max_cells_per_leaf = 256;  // clipped only: per axis, bounds the work of one huge leaf
  // The blended surface (core::Blend: one continuous f over the cells, what the renderer
  // traces by default), or each leaf's quadric clipped to its box (the thesis's surface).
  bool blend = true;
  double blend_margin = core::Blend::kMarginFraction;  // the blend's margin fraction
  // Blended only: a grid cube near a sharp-feature cell whose surface normals spread by more
  // than this angle (degrees) gets a vertex on its crease or corner (0: creases are cut).
  double crease_angle = 30;
};

// Marching tetrahedra: each grid cube split into the 6 Kuhn tetrahedra along its main
// diagonal, so the triangulation of a face is the same seen from both sides; triangles wind
// counter-clockwise seen from outside (the f > 0 / grad side), normals are the gradient
// normalized. Two surfaces:
//
// Blended (options.blend, the default): ONE grid over `root` (vertex i on axis a at
// root.lo[a] + (i - 1/2) * step: none on the root's faces), f evaluated once per grid vertex
// through a cell whose closed box holds it (CellSet::value: the same bits through any of them). f
// is not defined in empty cells nor outside the root box; a grid vertex there but within a step
// (per axis) of a non-empty cell's box takes f's value at the nearest point of the nearest such box
// (lowest index on ties), so a surface passing within a grid step of an empty cell is not cut open.
// Farther vertices are undefined and every tetrahedron touching one is skipped: where the surface
// runs into an empty cell or out of the root box (the tracer ends it on that face) the mesh ends
// about a step beyond, with boundary edges. A vertex is the root of f (or that extension) on its
// grid edge (oriented from the lower grid vertex to the higher) after a fixed number of Illinois
// steps: a function of the edge alone, shared by every tetrahedron using the edge, so the mesh is
// exactly closed (watertight) wherever the surface stays inside defined tetrahedra. Creases
// (options.crease_angle): in a cube near a sharp-feature cell whose vertex normals spread by more
// than the angle, the cube's triangles become a fan around one vertex where their tangent planes
// meet (on the crease, or the corner), and the edges crossing the crease between two such vertices
// are flipped along it (Extended Marching Cubes; the cube's boundary is kept, so closed stays
// closed). Only the blocks of the grid that meet a cell's box are visited (memory proportional to
// the visited region and the output, never the whole grid); blocks run in parallel (TBB) and are
// joined in a fixed order: the output is identical for any thread count.
//
// Clipped (!options.blend): every cell's quadric inside its own box, on its own grid. Vertices
// are exact roots of F on the grid edges (the edge is a ray segment: the ray kernel solves
// it), normals grad F. Vertices with bit-identical positions are merged, also across cells, so
// only a model whose neighbouring quadrics agree on shared faces is watertight.
//
// Coordinates stay in the cells' (normalized) frame.
io::TriangleMesh polygonize(std::span<const core::LeafCell> cells, const Box3& root,
                            const PolygonizeOptions& options = {});

// A cell set's surface (blended unless set.blend() is null; options.blend is not read), mapped
// to input coordinates by set.transform().
io::TriangleMesh polygonize(const core::CellSet& set, const Box3& root,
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
