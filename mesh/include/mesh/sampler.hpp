#pragma once
// Area-uniform random samples on a triangle mesh, for dense clouds with a known ground truth.
#include <cstddef>
#include <cstdint>

#include "io/point_cloud.hpp"
#include "io/triangle_mesh.hpp"

namespace quadrics::mesh {

struct SampleOptions {
  std::size_t count = 0;
  // Gaussian noise: sigma as a fraction of the bounding-box diagonal of the mesh's vertices.
  // Each sample moves along its (exact) face normal by sigma * diagonal * N(0, 1), so its
  // distance to the surface is what is noisy and its normal stays the face normal.
  double noise = 0;
  std::uint64_t seed = 1;
  // Outliers: round(outliers * count) extra points, uniform in the mesh's bounding box, each
  // with a uniformly random unit normal, appended after the surface samples (for testing
  // outlier removal; not part of `count`).
  double outliers = 0;
};

struct SampleStats {
  double area = 0;                       // total surface area
  double diagonal = 0;                   // bounding-box diagonal of the vertices
  std::size_t degenerate_triangles = 0;  // zero-area triangles, never sampled
};

// `options.count` points, each on a triangle chosen with probability proportional to its
// area, uniform inside it, with that triangle's unit normal (orientation by the vertex order,
// counter-clockwise = front). Sample i depends only on (seed, i): the result is the same
// whatever the number of threads. Throws std::runtime_error for a zero count, a negative or
// non-finite noise, a negative or non-finite outlier fraction, out-of-range indices, or a mesh
// without area.
io::PointCloud sample_mesh(const io::TriangleMesh& mesh, const SampleOptions& options,
                           SampleStats* stats = nullptr);

}  // namespace quadrics::mesh
