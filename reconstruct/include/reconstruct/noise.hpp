#pragma once
// How noisy a cloud is: the spread of its points off their local tangent planes.
#include "io/point_cloud.hpp"
#include "reconstruct/spatial_index.hpp"

namespace quadrics::reconstruction {

// The median, over up to `probes` points spread evenly over the cloud's order, of the RMS
// distance of their k nearest points (from `index`, built over `cloud`) to the least-squares
// height field over their PCA plane (degrees of freedom restored). The height field absorbs
// the surface's curvature, so on a clean sample it is far below the spacing (a sparse torus
// of 3000 points: 1e-5 of its size) while noise of standard deviation sigma along the normals
// gives about sigma. 0 for clouds of fewer than 2k points. Deterministic.
double estimate_noise(const io::PointCloud& cloud, const PointIndex& index,
                      std::size_t probes = 2048, std::size_t k = 64);

}  // namespace quadrics::reconstruction
