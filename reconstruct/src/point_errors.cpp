#include "reconstruct/point_errors.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>

namespace quadrics::reconstruction {
namespace {

// Lists longer than this are summed in parallel.
constexpr std::size_t kParallelGrain = 32768;
// The noise floor: RMS within this many times the noise; octants of at least this many points,
// their means within this many standard errors of the noise. 1.5 rather than 3, a looser test,
// makes smaller cells, whose overlapping fits the blend averages: bunny 1M, 0.1 % noise, with
// the noisy regime's fits, Chamfer 9.6e-5 from 33,422 functions (at 2: 1.07e-4; at 1.25: 9.5e-5
// from a third more functions; measured with the slopes at a fixed weight).
constexpr double kNoiseFloor = 1.5;
constexpr std::size_t kMinOctantPoints = 8;
constexpr double kOctantStandardErrors = 1.5;

// p moved along grad F to the first-order zero of F, given F's value there (p where grad F
// vanishes).
Vec3 foot_point(const QuadricFit& fit, const Vec3& p, double value) {
  const Vec3 g = fit.gradient(p);
  const double g2 = g[0] * g[0] + g[1] * g[1] + g[2] * g[2];
  if (!(g2 > 0)) return p;
  const double t = value / g2;
  return {p[0] - t * g[0], p[1] - t * g[1], p[2] - t * g[2]};
}

}  // namespace

std::size_t PointErrors::count() const {
  std::size_t n = 0;
  for (const std::size_t c : octant_count) n += c;
  return n;
}

double PointErrors::rms() const {
  const std::size_t n = count();
  return n ? std::sqrt(sum_squares / double(n)) : 0.0;
}

PointErrors& PointErrors::operator+=(const PointErrors& o) {
  max = std::max(max, o.max);
  sum_squares += o.sum_squares;
  for (std::size_t b = 0; b < 8; ++b)
    octant_sum[b] += o.octant_sum[b], octant_count[b] += o.octant_count[b];
  return *this;
}

PointErrors point_errors(const QuadricFit& fit, const Box3& box, const io::PointCloud& cloud,
                         std::span<const std::uint32_t> points) {
  const Vec3 mid = box.center();
  auto range = [&](std::size_t begin, std::size_t end, PointErrors e) {
    for (std::size_t k = begin; k < end; ++k) {
      const Vec3 p = cloud.point(points[k]);
      const double d = fit.taubin_distance(p);
      e.max = std::max(e.max, d);
      e.sum_squares += d * d;
      const double value = fit.eval(p);
      const Vec3 o = foot_point(fit, p, value);
      const std::size_t octant = (o[0] >= mid[0]) | (o[1] >= mid[1]) << 1 | (o[2] >= mid[2]) << 2;
      e.octant_sum[octant] += value > 0 ? d : -d;
      ++e.octant_count[octant];
    }
    return e;
  };
  if (points.size() <= kParallelGrain) return range(0, points.size(), {});
  return tbb::parallel_deterministic_reduce(
      tbb::blocked_range<std::size_t>(0, points.size(), 4096), PointErrors{},
      [&](const tbb::blocked_range<std::size_t>& r, PointErrors e) {
        return range(r.begin(), r.end(), e);
      },
      [](PointErrors x, const PointErrors& y) { return x += y; }, tbb::simple_partitioner());
}

bool fits_within(const QuadricFit& fit, const io::PointCloud& cloud,
                 std::span<const std::uint32_t> points, double bound) {
  for (std::uint32_t i : points)
    if (!(fit.taubin_distance(cloud.point(i)) < bound)) return false;
  return true;
}

bool at_noise_floor(const PointErrors& e, double noise, double eps) {
  if (!(noise > 0) || e.rms() > kNoiseFloor * noise) return false;
  for (std::size_t b = 0; b < 8; ++b) {
    const std::size_t count = e.octant_count[b];
    if (count < kMinOctantPoints) continue;
    const double mean = e.octant_sum[b] / double(count);
    const double tolerance =
        std::max(0.5 * eps, kOctantStandardErrors * noise / std::sqrt(double(count)));
    if (std::abs(mean) > tolerance) return false;
  }
  return true;
}

}  // namespace quadrics::reconstruction
