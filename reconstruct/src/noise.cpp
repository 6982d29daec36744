#include "reconstruct/noise.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <vector>

#include "reconstruct/fit.hpp"

namespace quadrics::reconstruction {
namespace {

// The RMS distance of the points to their least-squares height field over their PCA plane
// (a quadratic in the plane's coordinates, so curvature is fitted, not counted as noise), with
// the residual's degrees of freedom restored: sqrt(sum r^2 / (k - 6)).
double height_field_residual(const std::vector<Vec3>& points) {
  const std::size_t k = points.size();
  Vec3 mean = Vec3::Zero();
  for (const Vec3& p : points) mean += p;
  mean /= double(k);
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (const Vec3& p : points) covariance += (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(covariance);
  FitSample sample;
  for (const Vec3& p : points) sample.add(p, Vec3::UnitZ(), 1.0);
  const Vec3 normal = eigen.eigenvectors().col(0);
  const QuadricFit fit = bivariate_quadric(fit_height_field(sample, mean, normal));
  double sum = 0;
  for (const Vec3& p : points) {
    const double r = fit.taubin_distance(p);
    sum += r * r;
  }
  return std::sqrt(sum / double(k - 6));
}

}  // namespace

double estimate_noise(const io::PointCloud& cloud, const PointIndex& index, std::size_t probes,
                      std::size_t k) {
  const std::size_t n = cloud.size();
  if (n < 2 * k || k < 8) return 0;
  probes = std::min(probes, n);
  std::vector<double> spreads;
  spreads.reserve(probes);
  std::vector<std::uint32_t> ids;
  std::vector<float> d2;
  std::vector<Vec3> points;
  for (std::size_t i = 0; i < probes; ++i) {
    index.nearest(cloud.point(i * n / probes), k, ids, d2);
    if (ids.size() < k) continue;
    points.clear();
    for (const std::uint32_t id : ids) points.push_back(cloud.point(id));
    spreads.push_back(height_field_residual(points));
  }
  if (spreads.empty()) return 0;
  auto middle = spreads.begin() + std::ptrdiff_t(spreads.size() / 2);
  std::nth_element(spreads.begin(), middle, spreads.end());
  return *middle;
}

}  // namespace quadrics::reconstruction
