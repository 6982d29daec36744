#pragma once
// How far a node's own points lie from its fit, and whether what is left is only noise (the
// noise floor): a max distance never falls below the noise, so on a noisy cloud the max alone
// would refine to the depth limit fitting noise.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "io/point_cloud.hpp"
#include "reconstruct/fit.hpp"

namespace quadrics::reconstruction {

// The Taubin distances of a node's points to the fit: max, sum of squares, and the signed sum
// and count in each octant of the node's box (a misfit shows in an octant's mean; noise
// averages out).
struct PointErrors {
  double max = 0, sum_squares = 0;
  std::array<double, 8> octant_sum{};
  std::array<std::size_t, 8> octant_count{};
  std::size_t count() const;
  double rms() const;
  PointErrors& operator+=(const PointErrors& o);
};

// The errors of cloud points `points` against `fit`, in the octants of `box`. A point counts in
// the octant of its foot on the surface (the point moved along grad F to the first-order zero
// of F): by the point itself, noise across a surface near a mid-plane of the box would sort the
// points above it into one octant and those below into the other, and their means would read
// as a misfit. Large lists are summed in parallel in fixed chunks combined in a fixed order:
// the same result for any thread count.
PointErrors point_errors(const QuadricFit& fit, const Box3& box, const io::PointCloud& cloud,
                         std::span<const std::uint32_t> points);

// Whether every one of `points` lies within `bound` of `fit` (Taubin distance): the check
// alone, stopping at the first point beyond.
bool fits_within(const QuadricFit& fit, const io::PointCloud& cloud,
                 std::span<const std::uint32_t> points, double bound);

// The noise floor: whether errors over the `eps` threshold are only the cloud's `noise` (both in
// normalized units; noise 0: never). The points' RMS distance is within 1.5 noise, and the mean
// signed distance in each octant of 8 or more points is within eps / 2, or within 1.5
// standard errors of the noise where that is larger. A systematic misfit still shows in the
// octants' means, which the noise barely moves.
bool at_noise_floor(const PointErrors& errors, double noise, double eps);

}  // namespace quadrics::reconstruction
