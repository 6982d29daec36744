#pragma once
// Sharp creases in the blended polygonizer (private to quadrics_mesh), after Kobbelt et al.'s
// Extended Marching Cubes (SIGGRAPH 2001), on marching tetrahedra's output. Marching cuts a
// crease within every grid cube it crosses (its vertices lie on grid edges, none on the
// crease), so a cube whose surface normals spread by more than the crease angle gets one
// feature vertex where the tangent planes of its surface vertices meet (the least-squares
// point, rank-truncated: on an edge, the point of the crease line nearest the vertices' mean;
// at a corner, the corner), and its patch is replaced by a fan from that vertex to the patch's
// boundary. The boundary lies on the cube's faces and is kept, so a closed mesh stays closed.
// Then the edge between two fans that crosses the crease is flipped into the crease: the
// crease becomes a chain of mesh edges through the feature vertices.
#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "io/triangle_mesh.hpp"
#include "quadric_core/vecmath.hpp"

namespace quadrics::mesh::detail {

using Triangle = std::array<std::uint32_t, 3>;

struct CreaseFan {
  Vec3 position, normal;  // the feature vertex, the unit mean of the patch's normals
  // The patch's boundary as directed edges (as its triangles traverse them), in loop order:
  // the fan is (feature vertex, u, v) for each.
  std::vector<std::array<std::uint32_t, 2>> boundary;
};

// Whether the normals of the patch's vertices spread by more than acos(cos_angle).
bool patch_normals_spread(std::span<const Triangle> patch, std::span<const Vec3> normals,
                          double cos_angle);

// The fan replacing one grid cube's patch (its triangles, indexing positions and unit
// normals), or nothing when the normals spread by at most acos(cos_angle), the patch is not one
// disk, no feature vertex lies in `cube` or a fan triangle would face against its boundary
// vertices' normals. The tangent planes are those of the patch's vertices and of the `more`
// vertices (the neighbouring cubes', for a cube the crease only clips).
std::optional<CreaseFan> crease_fan(std::span<const Triangle> patch,
                                    std::span<const std::uint32_t> more,
                                    std::span<const Vec3> positions, std::span<const Vec3> normals,
                                    const Box3& cube, double cos_angle);

// Flips each edge u-v whose two triangles (A, u, v) and (B, v, u) have feature vertices A and B
// (feature[i] != 0) into A-B, when A-B is not an edge yet and the flip brings the two
// triangles' normals closer to the normals of their other vertices (a crossing edge lies
// across the crease; A-B along it). Passes in a fixed order; returns the flips made.
std::size_t flip_crease_edges(io::TriangleMesh& mesh, std::span<const std::uint8_t> feature);

}  // namespace quadrics::mesh::detail
