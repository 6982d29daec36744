#pragma once
// Normals for bare XYZ clouds: PCA over the k nearest neighbours, then one consistent
// orientation (Hoppe et al. 1992) or orientation toward a sensor.
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "io/point_cloud.hpp"
#include "reconstruct/spatial_index.hpp"

namespace quadrics::reconstruction {

struct NormalOptions {
  std::size_t k = 16;  // neighbours per point, the point itself included
  // Single-view scans: flip each normal to face this position (the sensor) instead of
  // propagating an orientation over the neighbour graph.
  std::optional<Vec3> orient_toward;
};

struct NormalReport {
  std::size_t points = 0;
  std::size_t k = 0;  // neighbours actually used (k capped at the cloud size)
  // Neighbourhoods without a defined plane at k (collinear or coincident points) that found one
  // among up to 8k neighbours.
  std::size_t widened = 0;
  // Neighbourhoods without a plane even at 8k: they got a fallback normal (perpendicular to
  // the line through collinear points, +z for coincident ones). Never NaN.
  std::size_t degenerate = 0;
  // Connected parts of the neighbour graph, each seeded alone (0 with orient_toward).
  std::size_t components = 0;
  // Points where more than half of their k-1 neighbours have a normal facing the other way:
  // a quality signal (a consistent orientation of a smooth, well-sampled surface gives ~0).
  std::size_t disagreeing = 0;
  double seconds_index = 0, seconds_estimate = 0, seconds_orient = 0, seconds_quality = 0;
  std::size_t peak_memory_bytes = 0;

  double disagreement_fraction() const {
    return points ? static_cast<double>(disagreeing) / static_cast<double>(points) : 0.0;
  }
};

// The k nearest neighbours of every point (itself first), k per point, row-major.
struct NeighbourGraph {
  std::size_t k = 0;
  std::vector<std::uint32_t> neighbours;  // size() * k entries

  std::size_t size() const { return k ? neighbours.size() / k : 0; }
  const std::uint32_t* of(std::size_t i) const { return neighbours.data() + i * k; }
};

// Replaces the cloud's normals with estimated, oriented unit normals. Parallel with TBB (the
// caller limits threads with tbb::global_control); the result is identical for any thread
// count. Throws std::runtime_error for an empty cloud, k < 3 or non-finite coordinates.
void estimate_normals(io::PointCloud& cloud, const NormalOptions& options,
                      NormalReport* report = nullptr);

// The steps, for tests and callers that already hold a graph.
NeighbourGraph build_neighbour_graph(const io::PointCloud& cloud, const PointIndex& index,
                                     std::size_t k);
// Unoriented PCA normals (smallest-eigenvalue eigenvector of each neighbourhood covariance);
// `index` serves the wider neighbourhoods of degenerate points. Fills report->widened and
// report->degenerate.
void estimate_unoriented_normals(io::PointCloud& cloud, const PointIndex& index,
                                 const NeighbourGraph& graph, NormalReport* report = nullptr);
// Hoppe orientation: minimum spanning forest of the symmetrised graph weighted by
// 1 - |n_i . n_j|, each tree seeded at its highest point (largest z, then smallest index)
// with the normal turned up (+z, i.e. outward for a closed surface), then propagated.
// Returns the number of trees.
std::size_t orient_by_propagation(io::PointCloud& cloud, const NeighbourGraph& graph);
void orient_toward(io::PointCloud& cloud, const Vec3& sensor);
// The points whose orientation disagrees with most of their neighbours.
std::size_t count_disagreeing(const io::PointCloud& cloud, const NeighbourGraph& graph);

}  // namespace quadrics::reconstruction
