// estimate_normals: index, neighbour graph, PCA, orientation, quality.
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

#include "reconstruct/normals.hpp"
#include "util/error.hpp"
#include "util/memory.hpp"
#include "util/progress.hpp"

namespace quadrics::reconstruction {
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

void validate(const io::PointCloud& cloud, const NormalOptions& options) {
  if (cloud.empty()) quadrics::fail("normals", "the cloud has no points");
  if (options.k < 3)
    quadrics::fail("normals", "k = " + std::to_string(options.k) +
                                  " is too small (a plane needs at least 3 neighbours)");
  for (std::size_t i = 0; i < cloud.size(); ++i)
    if (!std::isfinite(cloud.x[i]) || !std::isfinite(cloud.y[i]) || !std::isfinite(cloud.z[i]))
      quadrics::fail("normals", "point " + std::to_string(i) + " has a non-finite coordinate");
  if (options.orient_toward)
    for (double c : *options.orient_toward)
      if (!std::isfinite(c)) quadrics::fail("normals", "the sensor position is not finite");
}

// The cloud's bounding box as a map into a frame of unit size (centre at 0, largest extent 1).
// Normals do not change under it (a translation and a uniform positive scale), but the index's
// squared distances, computed in float, overflow beyond ~1e19 and underflow below ~1e-22 in
// the input's units: estimating in this frame makes the result the same at any scale.
struct UnitFrame {
  Vec3 centre = Vec3::Zero();
  double inv_extent = 1;
  Vec3 apply(const Vec3& p) const { return (p - centre) * inv_extent; }
};

UnitFrame unit_frame(const io::PointCloud& cloud) {
  Vec3 lo = Vec3::Constant(INFINITY), hi = Vec3::Constant(-INFINITY);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Vec3 p = cloud.point(i);
    lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  }
  UnitFrame frame;
  frame.centre = 0.5 * (lo + hi);
  const double extent = (hi - lo).maxCoeff();
  frame.inv_extent = extent > 0 && std::isfinite(1 / extent) ? 1 / extent : 1;
  return frame;
}

// The cloud's points in `frame`, renumbered along a Morton curve: neighbours then sit close in
// memory, which makes the graph passes (edges, propagation, quality) about twice as fast on a
// cloud stored in scan or random order.
io::PointCloud renumbered(const io::PointCloud& cloud, const std::vector<std::uint32_t>& order,
                          const UnitFrame& frame) {
  io::PointCloud out;
  out.x.resize(order.size()), out.y.resize(order.size()), out.z.resize(order.size());
  for (std::size_t j = 0; j < order.size(); ++j) {
    const Vec3 p = frame.apply(cloud.point(order[j]));
    out.x[j] = float(p[0]), out.y[j] = float(p[1]), out.z[j] = float(p[2]);
  }
  return out;
}

void copy_normals_back(const io::PointCloud& local, const std::vector<std::uint32_t>& order,
                       io::PointCloud& cloud) {
  cloud.nx.resize(order.size()), cloud.ny.resize(order.size()), cloud.nz.resize(order.size());
  for (std::size_t j = 0; j < order.size(); ++j) {
    cloud.nx[order[j]] = local.nx[j], cloud.ny[order[j]] = local.ny[j],
    cloud.nz[order[j]] = local.nz[j];
  }
}

}  // namespace

void estimate_normals(io::PointCloud& cloud, const NormalOptions& options, NormalReport* report) {
  validate(cloud, options);
  NormalReport unused;
  NormalReport& r = report ? *report : unused;
  r = NormalReport{};
  r.points = cloud.size();
  Stopwatch clock;
  const std::vector<std::uint32_t> order = morton_order(cloud);
  const UnitFrame frame = unit_frame(cloud);
  io::PointCloud local = renumbered(cloud, order, frame);
  NeighbourGraph graph;
  {
    const PointIndex index(local);
    graph = build_neighbour_graph(local, index, options.k);
    r.seconds_index = clock.lap();
    estimate_unoriented_normals(local, index, graph, &r);
    r.seconds_estimate = clock.lap();
  }
  r.k = graph.k;
  if (options.orient_toward) {
    orient_toward(local, frame.apply(*options.orient_toward));
    r.components = 0;
  } else {
    r.components = orient_by_propagation(local, graph);
  }
  r.seconds_orient = clock.lap();
  r.disagreeing = count_disagreeing(local, graph);
  copy_normals_back(local, order, cloud);
  r.seconds_quality = clock.lap();
  r.peak_memory_bytes = util::peak_memory_bytes();
}

}  // namespace quadrics::reconstruction
