#include "quadric_core/blend_statistics.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <numbers>

#include "quadric_core/face_contacts.hpp"

namespace quadrics::core {

RegionStatistics region_statistics(const Blend& blend, std::span<const LeafCell> cells) {
  RegionStatistics s;
  s.regions = blend.regions().size();
  for (const Blend::Region& r : blend.regions()) {
    const std::uint32_t* ids = blend.region_weighers(r);
    const std::uint64_t counting = detail::counting_weighers(r.count, r.fillers);
    const std::size_t n = std::size_t(std::popcount(counting));
    if (s.by_weighers.size() <= n) s.by_weighers.resize(n + 1, 0);
    ++s.by_weighers[n];
    const Vec3 center = r.box.center();
    int ramps = 0;  // the most ramping axes of one counting cell
    // One cell alone: f is its quadric (its weight divides out), traced by the quadratic formula.
    for (std::uint64_t m = n > 1 ? counting : 0; m != 0; m &= m - 1) {
      const std::uint32_t j = ids[std::countr_zero(m)];
      int axes = 0;
      for (int a = 0; a < 3; ++a) axes += detail::region_ramp(blend, j, a, center[a]).ramps;
      ramps = std::max(ramps, cells[j].surface.kind == CellKind::Filler ? 0 : axes);
    }
    ++s.by_degree[std::size_t(ramps)];
  }
  return s;
}

namespace {

using detail::scaled_gradient;
using detail::scaled_value;

double angle_deg(const Vec3& a, const Vec3& b) {
  const double cosine = a.dot(b) / (a.norm() * b.norm());
  return std::acos(std::clamp(cosine, -1.0, 1.0)) * 180 / std::numbers::pi;
}

}  // namespace

FaceDisagreement face_disagreement(std::span<const LeafCell> cells) {
  constexpr int kGrid = 16;  // intervals per side of the shared rectangle
  auto box = [&](std::size_t i) -> const Box3& { return cells[i].surface.box; };
  FaceDisagreement d;
  for_each_face_contact(cells.size(), box, [&](std::uint32_t lo, std::uint32_t hi, int a) {
    const ClippedQuadric& p = cells[lo].surface;
    const ClippedQuadric& q = cells[hi].surface;
    auto fitted = [](const ClippedQuadric& c) {
      return c.kind != CellKind::Filler && c.kind != CellKind::Empty;
    };
    if (!fitted(p) || !fitted(q)) return;
    const int b = (a + 1) % 3, c = (a + 2) % 3;
    const double b0 = std::max(p.box.lo[b], q.box.lo[b]), b1 = std::min(p.box.hi[b], q.box.hi[b]);
    const double c0 = std::max(p.box.lo[c], q.box.lo[c]), c1 = std::min(p.box.hi[c], q.box.hi[c]);
    const double extent = std::min(p.box.extent(a), q.box.extent(a));
    double angle = -1, step = 0;
    for (int i = 0; i <= kGrid; ++i)
      for (int k = 0; k <= kGrid; ++k) {
        Vec3 x;
        x[a] = p.box.hi[a];
        x[b] = b0 + (b1 - b0) * i / kGrid;
        x[c] = c0 + (c1 - c0) * k / kGrid;
        const double gp = scaled_value(p, x), gq = scaled_value(q, x);
        if (std::min(std::abs(gp), std::abs(gq)) > FaceDisagreement::kNearSurface * extent)
          continue;
        angle = std::max(angle, angle_deg(scaled_gradient(p, x), scaled_gradient(q, x)));
        step = std::max(step, std::abs(gp - gq) / extent);
      }
    if (angle < 0) return;  // no point of the grid lies near the surface
    d.angles_deg.push_back(angle);
    d.steps.push_back(step);
  });
  std::sort(d.angles_deg.begin(), d.angles_deg.end());
  std::sort(d.steps.begin(), d.steps.end());
  return d;
}

double quantile(std::span<const double> ascending, double q) {
  if (ascending.empty()) return std::numeric_limits<double>::quiet_NaN();
  const double rank = std::round(q * double(ascending.size() - 1));
  return ascending[std::size_t(std::clamp(rank, 0.0, double(ascending.size() - 1)))];
}

}  // namespace quadrics::core
