#pragma once
#include <embree3/rtcore.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "io/triangle_mesh.hpp"

namespace quadrics::mesh {

// Exact (double precision) point-to-triangle distances to a mesh; Embree's point-query BVH
// only prunes candidates. Holds a reference to the mesh: it must outlive this object.
// Triangles of zero area are left out of the BVH: Embree's point queries miss the true nearest
// triangle near them (a mesh of a face lying on its grid's planes, 2.3M of 3.1M triangles
// degenerate, gave distances of 0.11 at points on it); a degenerate triangle is a segment or a
// point, which its neighbours' edges cover on a connected mesh.
class MeshDistance {
 public:
  explicit MeshDistance(const io::TriangleMesh& mesh);
  ~MeshDistance();
  MeshDistance(const MeshDistance&) = delete;
  MeshDistance& operator=(const MeshDistance&) = delete;

  double distance(const std::array<double, 3>& p) const;

 private:
  const io::TriangleMesh& mesh_;
  std::vector<std::uint32_t> kept_;  // Embree's primID -> triangle index: those with area
  RTCDevice device_ = nullptr;
  RTCScene scene_ = nullptr;
};

// Closest point on triangle (a, b, c) to p (Ericson, Real-Time Collision Detection, 5.1.5).
std::array<double, 3> closest_point_on_triangle(const std::array<double, 3>& p,
                                                const std::array<double, 3>& a,
                                                const std::array<double, 3>& b,
                                                const std::array<double, 3>& c);

// The diagonal of the bounding box of the mesh's vertices (the unit of accuracy figures).
double vertex_box_diagonal(const io::TriangleMesh& mesh);

// Mean and max distance of a set of points to a mesh (parallel with TBB; the sums are
// reduced in a fixed order so the result does not depend on the thread count).
struct DistanceSummary {
  double mean = 0;
  double max = 0;
};
DistanceSummary summarize_distances(const MeshDistance& to_mesh, std::span<const float> x,
                                    std::span<const float> y, std::span<const float> z);

}  // namespace quadrics::mesh
