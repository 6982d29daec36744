#pragma once
// What a blend is made of, and how far its cells disagree where they meet: the figures behind
// its cost (how many cells weigh in a searched region, and the degree of the polynomial the
// search solves there) and behind its width (neighbouring quadrics, each fitted to its own
// points, meet at their shared faces at an angle; a narrow band turns that angle into a visible
// crease). `quadrics info --blend` prints them.
#include <array>
#include <cstddef>
#include <span>
#include <vector>

#include "quadric_core/blend.hpp"
#include "quadric_core/clipped_quadric.hpp"

namespace quadrics::core {

struct RegionStatistics {
  std::size_t regions = 0;  // Blend::regions: the boxes the search may run in
  // by_weighers[n]: regions where n cells count (the fitted ones, or the fillers where none is).
  std::vector<std::size_t> by_weighers;
  // by_degree[i]: regions whose polynomial g has degree 2 + 3 i along a ray: the most axes (i)
  // on which one counting cell's weight ramps there (2 where one cell alone counts: f is its
  // quadric).
  std::array<std::size_t, 4> by_degree{};
};
RegionStatistics region_statistics(const Blend& blend, std::span<const LeafCell> cells);

// Per pair of fitted cells sharing a face (for_each_face_contact) where the surface crosses
// that face: the largest angle between the two cells' gradients, in degrees, and the largest
// difference of their values G (normalized units) over the narrower cell's extent across the
// face, at the points of a 17 x 17 grid on the shared rectangle that lie near the surface
// (either |G| within kNearSurface of that extent). Both ascending, one entry per such pair.
struct FaceDisagreement {
  static constexpr double kNearSurface = 0.02;
  std::vector<double> angles_deg, steps;
};
FaceDisagreement face_disagreement(std::span<const LeafCell> cells);

// The q-quantile (q in [0, 1]) of ascending values, the nearest rank; NaN when there are none.
double quantile(std::span<const double> ascending, double q);

}  // namespace quadrics::core
