#include "quadric_core/box_sign.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace quadrics::core {
namespace {

// The sheet's F at the box's center, and a bound on |F - F(center)| over the box: on a box with
// half-extents h (local coordinates), F(x + e) = F(x) + grad F(x).e + e^T M e exactly, so the
// change is at most sum |g_a| h_a + sum |M_ab| h_a h_b, widened for rounding (in the box's size
// and in F's terms).
struct SheetSpread {
  double center, spread;
};
SheetSpread sheet_spread(const ClippedQuadric& cell, int sheet, const Vec3& lo, const Vec3& hi) {
  const Quadric& q = cell.sheet(sheet);
  Vec3 p, h;
  for (int a = 0; a < 3; ++a) {
    p[a] = 0.5 * (lo[a] + hi[a]);
    h[a] = 0.5 * (hi[a] - lo[a]) * cell.frame.inv_scale * (1 + 1e-6);
  }
  const Vec3 x = cell.frame.to_local(p);
  const double f = q.eval(x[0], x[1], x[2]);
  const Vec3 g = q.gradient(x[0], x[1], x[2]);
  const double m[3][3] = {
      {q.c[0], q.c[1], q.c[2]}, {q.c[1], q.c[4], q.c[5]}, {q.c[2], q.c[5], q.c[7]}};
  double reach = 0, terms = std::abs(q.c[9]);
  const double lin[3] = {q.c[3], q.c[6], q.c[8]};
  for (int a = 0; a < 3; ++a) {
    reach += std::abs(g[a]) * h[a];
    terms += 2 * std::abs(lin[a] * x[a]);
    for (int b = 0; b < 3; ++b) {
      reach += std::abs(m[a][b]) * h[a] * h[b];
      terms += std::abs(m[a][b]) * std::abs(x[a] * x[b]);
    }
  }
  return {f, reach * (1 + 1e-6) + 1e-9 * terms};
}

int sheet_strict_sign(const ClippedQuadric& cell, int sheet, const Vec3& lo, const Vec3& hi) {
  const auto [f, bound] = sheet_spread(cell, sheet, lo, hi);
  return f > bound ? 1 : f < -bound ? -1 : 0;
}

}  // namespace

int strict_sign_on_box(const ClippedQuadric& cell, const Vec3& lo, const Vec3& hi) {
  int signs[kMaxSheets] = {};
  for (int s = 0; s < cell.sheet_count; ++s) signs[s] = sheet_strict_sign(cell, s, lo, hi);
  return cell.combine(signs);
}

std::array<double, 2> value_range_on_box(const ClippedQuadric& cell, const Vec3& lo,
                                         const Vec3& hi) {
  double low[kMaxSheets] = {}, high[kMaxSheets] = {};
  for (int s = 0; s < cell.sheet_count; ++s) {
    const auto [f, bound] = sheet_spread(cell, s, lo, hi);
    low[s] = f - bound, high[s] = f + bound;
  }
  // max and min are monotone: the combination of the ends bounds the combination.
  const double scale = 1 / cell.frame.inv_scale;
  return {cell.combine(low) * scale, cell.combine(high) * scale};
}

int region_sign_on_box(const Blend& blend, std::span<const LeafCell> cells,
                       const Blend::Region& region, const Vec3& lo, const Vec3& hi) {
  return region_sign_on_box(
      blend, cells, std::span<const std::uint32_t>(blend.region_weighers(region), region.count),
      region.fillers, lo, hi);
}

int region_sign_on_box(const Blend& blend, std::span<const LeafCell> cells,
                       std::span<const std::uint32_t> weighers, std::uint64_t fillers,
                       const Vec3& lo, const Vec3& hi) {
  std::array<double, 2> ranges[64];
  const std::span<const std::uint32_t> counted =
      weighers.first(std::min<std::size_t>(weighers.size(), 64));
  for (std::uint64_t m = detail::counting_weighers(counted.size(), fillers); m != 0; m &= m - 1) {
    const int i = __builtin_ctzll(m);
    ranges[i] = value_range_on_box(cells[counted[std::size_t(i)]].surface, lo, hi);
  }
  return region_sign_on_box(blend, counted, fillers,
                            std::span<const std::array<double, 2>>(ranges, counted.size()), lo, hi);
}

int region_sign_on_box(const Blend& blend, std::span<const std::uint32_t> weighers,
                       std::uint64_t fillers, std::span<const std::array<double, 2>> value_ranges,
                       const Vec3& lo, const Vec3& hi) {
  detail::TermBounds<double> bounds{0, 0, 0};
  for (std::uint64_t m = detail::counting_weighers(weighers.size(), fillers); m != 0; m &= m - 1) {
    const int i = __builtin_ctzll(m);
    const std::uint32_t j = weighers[std::size_t(i)];
    const auto [gmin, gmax] = value_ranges[std::size_t(i)];
    // The weight's range: each axis ramp is monotone on a box inside one region.
    detail::WeightRange<double> w{1, 1};
    for (int a = 0; a < 3; ++a) {
      const double r0 = blend.ramp(j, a, lo[a]), r1 = blend.ramp(j, a, hi[a]);
      w.min *= std::min(r0, r1), w.max *= std::max(r0, r1);
    }
    bounds = detail::add_term(bounds, w, gmin, gmax);
  }
  return detail::keeps_positive(bounds) ? 1 : detail::keeps_negative(bounds) ? -1 : 0;
}

bool weighs_on_box(const Blend& blend, std::uint32_t j, const Vec3& lo, const Vec3& hi) {
  const Box3& grown = blend.grown_box(j);
  for (int a = 0; a < 3; ++a)
    if (!(grown.lo[a] < hi[a] && grown.hi[a] > lo[a])) return false;
  return true;
}

std::optional<int> weighted_sign_on_box(const Blend& blend, std::span<const LeafCell> cells,
                                        std::uint32_t j, const Vec3& lo, const Vec3& hi) {
  if (!weighs_on_box(blend, j, lo, hi)) return std::nullopt;
  const Box3& grown = blend.grown_box(j);
  Vec3 clo, chi;  // the box cut to j's grown box
  for (int a = 0; a < 3; ++a) {
    clo[a] = std::max(lo[a], grown.lo[a]);
    chi[a] = std::min(hi[a], grown.hi[a]);
  }
  return strict_sign_on_box(cells[j].surface, clo, chi);
}

BlendSign blend_sign_on_box(const Blend& blend, std::span<const LeafCell> cells, std::uint32_t k,
                            const Vec3& lo, const Vec3& hi) {
  int common = 0;
  bool any = false;
  // False when f may vanish on the box.
  auto visit = [&](std::uint32_t j) {
    const std::optional<int> sign = weighted_sign_on_box(blend, cells, j, lo, hi);
    if (!sign) return true;  // no weight on the box
    if (*sign == 0 || (any && *sign != common)) return false;
    common = *sign, any = true;
    return true;
  };
  if (!visit(k)) return BlendSign::MayVanish;
  for (const std::uint32_t j : blend.neighbors(k))
    if (!visit(j)) return BlendSign::MayVanish;
  return !any ? BlendSign::Unweighted : common > 0 ? BlendSign::Positive : BlendSign::Negative;
}

}  // namespace quadrics::core
