// estimate_normals: index, neighbour graph, PCA, orientation, quality.
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

#include "quadric_core/progress.hpp"
#include "reconstruct/normals.hpp"

namespace quadrics {
namespace {

class Stopwatch {
 public:
  double lap() {
    const auto now = std::chrono::steady_clock::now();
    const double seconds = std::chrono::duration<double>(now - last_).count();
    last_ = now;
    return seconds;
  }

 private:
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};

void validate(const PointCloud& cloud, const NormalOptions& options) {
  if (cloud.empty()) throw std::runtime_error("normals: the cloud has no points");
  if (options.k < 3)
    throw std::runtime_error("normals: k = " + std::to_string(options.k) +
                             " is too small (a plane needs at least 3 neighbours)");
  for (std::size_t i = 0; i < cloud.size(); ++i)
    if (!std::isfinite(cloud.x[i]) || !std::isfinite(cloud.y[i]) || !std::isfinite(cloud.z[i]))
      throw std::runtime_error("normals: point " + std::to_string(i) +
                               " has a non-finite coordinate");
  if (options.orient_toward)
    for (double c : *options.orient_toward)
      if (!std::isfinite(c)) throw std::runtime_error("normals: the sensor position is not finite");
}

}  // namespace

void estimate_normals(PointCloud& cloud, const NormalOptions& options, NormalReport* report) {
  validate(cloud, options);
  NormalReport local;
  NormalReport& r = report ? *report : local;
  r = NormalReport{};
  r.points = cloud.size();
  Stopwatch clock;
  NeighbourGraph graph;
  {
    const PointIndex index(cloud);
    graph = build_neighbour_graph(cloud, index, options.k);
    r.seconds_index = clock.lap();
    estimate_unoriented_normals(cloud, index, graph, &r);
    r.seconds_estimate = clock.lap();
  }
  r.k = graph.k;
  if (options.orient_toward) {
    orient_toward(cloud, *options.orient_toward);
    r.components = 0;
  } else {
    r.components = orient_by_propagation(cloud, graph);
  }
  r.seconds_orient = clock.lap();
  r.disagreeing = count_disagreeing(cloud, graph);
  r.seconds_quality = clock.lap();
  r.peak_memory_bytes = peak_memory_bytes();
}

}  // namespace quadrics
