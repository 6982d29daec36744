#include "reconstruct/outliers.hpp"

#include <tbb/parallel_for.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "reconstruct/spatial_index.hpp"
#include "util/error.hpp"

namespace quadrics::reconstruction {
namespace {

constexpr double kMaxNormalAngle = 60 * std::numbers::pi / 180;

// What a point's k nearest other points say about it: their mean distance to it, and its
// distance to their least-squares plane.
struct NeighbourhoodFit {
  std::vector<float> mean_distance, plane_distance;
  // n . (the neighbours' mean normal, unit) when the cloud has normals.
  std::vector<float> normal_cosine;
};

NeighbourhoodFit fit_neighbourhoods(const io::PointCloud& cloud, std::size_t k) {
  const PointIndex index(cloud);
  NeighbourhoodFit fit;
  fit.mean_distance.resize(cloud.size());
  fit.plane_distance.resize(cloud.size());
  if (cloud.has_normals()) fit.normal_cosine.resize(cloud.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, cloud.size(), 1024),
                    [&](const tbb::blocked_range<std::size_t>& range) {
                      std::vector<std::uint32_t> ids;
                      std::vector<float> d2;
                      for (std::size_t i = range.begin(); i != range.end(); ++i) {
                        index.nearest(cloud.point(i), k + 1, ids, d2);  // the first is i itself
                        double sum = 0;
                        Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
                        for (std::size_t j = 1; j < ids.size(); ++j) {
                          sum += std::sqrt(double(d2[j]));
                          centroid += cloud.point(ids[j]);
                        }
                        const double count = double(ids.size() > 1 ? ids.size() - 1 : 1);
                        centroid /= count;
                        Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
                        for (std::size_t j = 1; j < ids.size(); ++j) {
                          const Eigen::Vector3d d = cloud.point(ids[j]) - centroid;
                          covariance += d * d.transpose();
                        }
                        const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(covariance);
                        const Eigen::Vector3d normal = eigen.eigenvectors().col(0);
                        fit.mean_distance[i] = float(sum / count);
                        fit.plane_distance[i] =
                            float(std::abs(normal.dot(cloud.point(i) - centroid)));
                        if (cloud.has_normals()) {
                          Eigen::Vector3d mean_normal = Eigen::Vector3d::Zero();
                          for (std::size_t j = 1; j < ids.size(); ++j)
                            mean_normal += cloud.normal(ids[j]);
                          const double length = mean_normal.norm();
                          fit.normal_cosine[i] =
                              length > 0 ? float(cloud.normal(i).dot(mean_normal) / length) : 1.0f;
                        }
                      }
                    });
  return fit;
}

double quantile(std::vector<float> values, double q) {
  auto at = values.begin() + std::ptrdiff_t(q * double(values.size() - 1));
  std::nth_element(values.begin(), at, values.end());
  return *at;
}

// Keeps the points for which keep(i) holds, in order; returns how many were removed.
template <class Keep>
std::size_t keep_if(io::PointCloud& cloud, Keep keep) {
  const bool normals = cloud.has_normals();
  std::size_t kept = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (!keep(i)) continue;
    cloud.x[kept] = cloud.x[i], cloud.y[kept] = cloud.y[i], cloud.z[kept] = cloud.z[i];
    if (normals)
      cloud.nx[kept] = cloud.nx[i], cloud.ny[kept] = cloud.ny[i], cloud.nz[kept] = cloud.nz[i];
    ++kept;
  }
  const std::size_t removed = cloud.size() - kept;
  for (std::vector<float>* v : {&cloud.x, &cloud.y, &cloud.z}) v->resize(kept);
  if (normals)
    for (std::vector<float>* v : {&cloud.nx, &cloud.ny, &cloud.nz}) v->resize(kept);
  return removed;
}

}  // namespace

std::size_t remove_outliers(io::PointCloud& cloud, const OutlierOptions& options) {
  if (options.neighbours < 3) quadrics::fail("--remove-outliers", "needs at least 3 neighbours");
  if (!(options.ratio > 1) || !std::isfinite(options.ratio))
    quadrics::fail("--remove-outliers", "the distance ratio must be finite and > 1");
  if (cloud.size() <= 4 * options.neighbours) return 0;
  // Far from everything: a mean neighbour distance beyond ratio x the 25th percentile.
  NeighbourhoodFit fit = fit_neighbourhoods(cloud, options.neighbours);
  const double spacing = quantile(fit.mean_distance, 0.25);
  std::size_t removed = keep_if(cloud, [&](std::size_t i) {
    return double(fit.mean_distance[i]) <= options.ratio * spacing;
  });
  if (cloud.size() <= 4 * options.neighbours) return removed;
  // Near the surface but off it: farther from the plane of its neighbours than ratio x the
  // 25th percentile of such distances (noise and curvature), and than half the spacing; or a
  // normal more than kMaxNormalAngle off its neighbours' mean normal (at a right-angled crease
  // that mean lies 45 degrees from each side's).
  fit = fit_neighbourhoods(cloud, options.neighbours);
  const double off_plane =
      std::max(options.ratio * quantile(fit.plane_distance, 0.25), 0.5 * spacing);
  const double min_cosine = std::cos(kMaxNormalAngle);
  removed += keep_if(cloud, [&](std::size_t i) {
    return double(fit.plane_distance[i]) <= off_plane &&
           (fit.normal_cosine.empty() || double(fit.normal_cosine[i]) >= min_cosine);
  });
  return removed;
}

}  // namespace quadrics::reconstruction
