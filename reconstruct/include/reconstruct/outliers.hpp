#pragma once
// Removing outliers from a cloud before reconstruction: points far from every other point.
#include <cstddef>

#include "io/point_cloud.hpp"

namespace quadrics::reconstruction {

struct OutlierOptions {
  std::size_t neighbours = 16;
  double ratio = 3.0;
};

// Removes the outliers from the cloud (keeping the others' order) and returns how many, in two
// passes over the k = `neighbours` nearest points of each:
// - far from everything: the mean distance to them exceeds `ratio` times the cloud's 25th
//   percentile of that distance. Like Open3D's remove_statistical_outlier, but against a low
//   quantile instead of the mean plus a multiple of the deviation, which breaks down once
//   outliers are a large share of the cloud (with half the points uniform in the box, mean and
//   deviation are the outliers' own); a quantile holds until 75%.
// - near the surface but off it: the distance to their least-squares plane exceeds `ratio`
//   times the 25th percentile of such distances (noise and curvature) and half the spacing
//   (the 25th percentile above), or, in a cloud with normals, its normal is more than 60 degrees
//   off their mean normal. Outliers within that of the surface, with plausible normals, stay, as
//   noise would.
// A clean sample loses few points (a 1M-point bunny: see the README). Deterministic.
std::size_t remove_outliers(io::PointCloud& cloud, const OutlierOptions& options = {});

}  // namespace quadrics::reconstruction
