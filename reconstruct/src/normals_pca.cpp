// The k-nearest-neighbour graph and PCA normals.
#include <tbb/blocked_range.h>
#include <tbb/combinable.h>
#include <tbb/parallel_for.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "reconstruct/normals.hpp"

namespace quadrics::reconstruction {
namespace {

// Below this ratio of the middle to the largest eigenvalue (a spread 1e-4 times narrower
// across than along), the neighbourhood is a line, not a patch of surface.
constexpr double kCollinearRatio = 1e-8;
// Degenerate neighbourhoods are retried with k * 2, k * 4, k * 8 neighbours.
constexpr int kWidenings = 3;

// Batches of queries in the index's leaf order: consecutive queries hit the same tree nodes.
constexpr std::size_t kGrain = 1024;

enum class Shape { surface, line, point };

struct PlaneFit {
  Shape shape = Shape::point;
  Eigen::Vector3d normal{0.0, 0.0, 1.0};
};

// A unit vector perpendicular to `direction`: the coordinate axis least aligned with it,
// minus its component along it. Deterministic, so a line gets a reproducible normal.
Eigen::Vector3d perpendicular(const Eigen::Vector3d& direction) {
  Eigen::Index axis;
  direction.cwiseAbs().minCoeff(&axis);
  Eigen::Vector3d a = Eigen::Vector3d::Unit(axis);
  return (a - a.dot(direction) * direction).normalized();
}

template <class Indices>
PlaneFit fit_plane(const io::PointCloud& cloud, const Indices& ids, std::size_t count) {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (std::size_t n = 0; n < count; ++n) {
    const auto i = ids[n];
    centroid += Eigen::Vector3d(cloud.x[i], cloud.y[i], cloud.z[i]);
  }
  centroid /= static_cast<double>(count);
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (std::size_t n = 0; n < count; ++n) {
    const auto i = ids[n];
    const Eigen::Vector3d d = Eigen::Vector3d(cloud.x[i], cloud.y[i], cloud.z[i]) - centroid;
    covariance.selfadjointView<Eigen::Lower>().rankUpdate(d);
  }
  covariance = covariance.selfadjointView<Eigen::Lower>();
  // The closed-form 3x3 solver: about 5x faster than the iterative one, and accurate for the
  // eigenvector that matters here, whose eigenvalue is well separated on a surface patch.
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen;
  eigen.computeDirect(covariance);
  const Eigen::Vector3d& lambda = eigen.eigenvalues();  // ascending
  PlaneFit fit;
  if (!(lambda[2] > 0.0)) return fit;  // coincident points (or nothing finite)
  if (!(lambda[1] > kCollinearRatio * lambda[2])) {
    fit.shape = Shape::line;
    fit.normal = perpendicular(eigen.eigenvectors().col(2).normalized());
    return fit;
  }
  fit.shape = Shape::surface;
  fit.normal = eigen.eigenvectors().col(0).normalized();
  return fit;
}

// The degenerate point's plane from more and more neighbours; the last fit if none has one.
PlaneFit widen(const io::PointCloud& cloud, const PointIndex& index, std::size_t i, std::size_t k,
               PlaneFit fit, bool& widened) {
  std::vector<std::uint32_t> ids;
  std::vector<float> d2;
  for (int w = 1; w <= kWidenings && k < cloud.size(); ++w) {
    k = std::min(cloud.size(), k * 2);
    index.nearest(cloud.point(i), k, ids, d2);
    const PlaneFit wider = fit_plane(cloud, ids, ids.size());
    if (wider.shape == Shape::surface) {
      widened = true;
      return wider;
    }
    if (wider.shape == Shape::line) fit = wider;
  }
  return fit;
}

}  // namespace

NeighbourGraph build_neighbour_graph(const io::PointCloud& cloud, const PointIndex& index,
                                     std::size_t k) {
  NeighbourGraph graph;
  graph.k = std::min(k, cloud.size());
  graph.neighbours.resize(cloud.size() * graph.k);
  const auto& order = index.locality_order();
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, order.size(), kGrain), [&](const auto& r) {
    std::vector<std::uint32_t> ids;
    std::vector<float> d2;
    for (std::size_t o = r.begin(); o < r.end(); ++o) {
      const std::uint32_t i = order[o];
      index.nearest(cloud.point(i), graph.k, ids, d2);
      // The point itself goes first. With more than k copies of it at lower indices it is not
      // among its own k nearest (ties go to the lower index): it then replaces the farthest.
      auto self = std::find(ids.begin(), ids.end(), i);
      if (self == ids.end()) {
        self = ids.end() - 1;
        *self = i;
      }
      std::rotate(ids.begin(), self, self + 1);
      std::copy(ids.begin(), ids.end(), graph.neighbours.begin() + i * graph.k);
    }
  });
  return graph;
}

void estimate_unoriented_normals(io::PointCloud& cloud, const PointIndex& index,
                                 const NeighbourGraph& graph, NormalReport* report) {
  const std::size_t n = cloud.size();
  cloud.nx.resize(n), cloud.ny.resize(n), cloud.nz.resize(n);
  tbb::combinable<std::size_t> widened_count, degenerate_count;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kGrain), [&](const auto& r) {
    for (std::size_t i = r.begin(); i < r.end(); ++i) {
      PlaneFit fit = fit_plane(cloud, graph.of(i), graph.k);
      if (fit.shape != Shape::surface) {
        bool widened = false;
        fit = widen(cloud, index, i, graph.k, fit, widened);
        ++(widened ? widened_count.local() : degenerate_count.local());
      }
      cloud.nx[i] = static_cast<float>(fit.normal.x());
      cloud.ny[i] = static_cast<float>(fit.normal.y());
      cloud.nz[i] = static_cast<float>(fit.normal.z());
    }
  });
  if (report) {
    report->widened = widened_count.combine(std::plus<>());
    report->degenerate = degenerate_count.combine(std::plus<>());
  }
}

}  // namespace quadrics::reconstruction
