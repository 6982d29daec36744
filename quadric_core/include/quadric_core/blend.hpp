#pragma once
// One continuous implicit surface from the leaf cells: a partition of unity over their boxes.
//
//   f(p) = sum_j w_j(p) G_j(p) / sum_j w_j(p),   G_j = F_j / inv_scale_j
//
// G_j is cell j's quadric in units of the normalized frame (its local F, whose gradient is ~1 on
// its points, times the local-to-normalized length): the cells' functions are all roughly
// signed distances, so they blend on one scale. The weight w_j is a product over the axes of a
// C1 ramp (smoothstep): 1 on the cell's box shrunk by its margins (the inner box), 1/2 on its
// faces, 0 at and beyond its box grown by them (the grown box). A cell's margin on one face is
// a fraction (kMarginFraction by default) of the smallest extent, along that axis, of the cell and
// of every non-empty cell touching that face, so a big cell against several small ones (a
// T-junction) reaches no farther into them than they reach into it, and opposite ramps of a cell
// never overlap.
//
// Where f is defined: on every point of a cell's box (its own weight is >= 1/8 there, so the
// denominator is positive and f is C1 where the fitted cells weigh). A CellSet cut from a model
// adds a filler cell for each empty leaf (empty_fill.hpp): a tiny constant that weighs only
// where no fitted cell does, so f is defined on the whole root box; where the fitted weights
// end inside a filler, f jumps to the filler's sign and the surface closes there (a flat cap).
// The root box's own faces cap f < 0 the same way (root_faces). Deep inside a cell (its core
// box: no other cell's weight reaches there)
// f is that cell's own quadric and is traced by the quadratic formula; elsewhere the numerator
// g = sum_j w_j G_j (whose zeros are f's) is a polynomial of degree <= 11 along a ray inside
// each region (a box of the cell between the planes where some weight changes form), and its
// roots are found exactly from its Bernstein coefficients (see intersect_region). The regions
// where f may vanish are what the Embree plugin hands to Embree as primitives.
//
// Every value is a function of the point alone: the cells covering p are summed in increasing
// index order, whichever cell asks, so f on a face shared by two cells is bit-identical from
// both sides and a ray crossing the surface at a face is hit by one of them.
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <utility>
#include <vector>

#include "quadric_core/clipped_quadric.hpp"
#include "quadric_core/intersect.hpp"

namespace quadrics::core {

namespace detail {

// A cell's weight factor along axis a at coordinate x, and its derivative: smoothstep from the
// grown box's face (0) to the inner box's face (1), 1 between the inner box's faces. `inverse`
// holds 1 / the ramps' widths (lo: inner.lo - grown.lo, hi: grown.hi - inner.hi), so a ramp costs
// no division.
struct Ramp {
  double value, slope;
};
inline Ramp axis_ramp(const Box3& grown, const Box3& inner, const Box3& inverse, int a, double x) {
  if (!(x > grown.lo[a] && x < grown.hi[a])) return {0, 0};
  if (x < inner.lo[a]) {
    const double u = (x - grown.lo[a]) * inverse.lo[a];
    return {u * u * (3 - 2 * u), 6 * u * (1 - u) * inverse.lo[a]};
  }
  if (x > inner.hi[a]) {
    const double u = (grown.hi[a] - x) * inverse.hi[a];
    return {u * u * (3 - 2 * u), -6 * u * (1 - u) * inverse.hi[a]};
  }
  return {1, 0};
}

// G = F / inv_scale: a cell's function in normalized length units, what the blend weighs.
inline double scaled_value(const ClippedQuadric& q, const Vec3& p) {
  return q.eval(p) / q.frame.inv_scale;
}
// grad G in the normalized frame: the local gradient (the inv_scale factors cancel).
inline Vec3 scaled_gradient(const ClippedQuadric& q, const Vec3& p) {
  return q.local_gradient(q.frame.to_local(p));
}

}  // namespace detail

class Blend {
 public:
  // The default margin fraction. Wider bands blend more smoothly (bunny 1M, mean normal angle
  // to the mesh 2.4-2.7 deg at 0.4, 2.7-3.2 at 0.25); narrower ones leave more of each cell to
  // the quadratic formula and trace faster. Must lie in (0, 0.5): a cell's two ramps on one
  // axis never overlap.
  static constexpr double kMarginFraction = 0.4;

  // Margins, grown, inner and core boxes and neighbour lists of `cells` (fitted and filler
  // cells; none of kind Empty).
  // Throws std::invalid_argument when margin_fraction is not in (0, 0.5).
  explicit Blend(std::span<const LeafCell> cells, double margin_fraction = kMarginFraction);
  double margin_fraction() const { return margin_fraction_; }

  // The numerator g at p (normalized frame) over the cells covering p, which must lie in cell
  // k's box (so that k's neighbour list holds every cell covering it): sign(g) = sign(f), and
  // where a single cell covers p, g is that cell's G (no weight). NaN where no cell covers p.
  double value(std::span<const LeafCell> cells, std::uint32_t k, const Vec3& p) const;
  // grad f at p (same conditions), in the normalized frame.
  Vec3 gradient(std::span<const LeafCell> cells, std::uint32_t k, const Vec3& p) const;

  // The nearest zero of f on the ray inside cell k's (closed) box with t in [tnear, tfar]:
  // hit.t, hit.g* = grad f there, hit.u, v as the clipped kernel's (the position in the box).
  // The nearest hit of k's regions (intersect_region), the first region's on a tie.
  bool intersect(std::span<const LeafCell> cells, std::uint32_t k, const LaneRay<double>& ray,
                 LaneHit<double>& hit) const;

  // Cell k's box cut by every plane inside it where the weight of k or of a neighbour changes
  // form (the grown and inner boxes' faces): on each such box the cells weighing are fixed and
  // each weight is one polynomial, so g along a ray in it is one polynomial (split only where
  // a feature cell's sheets cross). A run of such boxes along z with the same weighers and no
  // weigher's plane between them is one region; k's core box is one region. The regions where
  // f cannot vanish (every weigher keeps one strict sign there, strict_sign_on_box, or bounds
  // of g do, region_sign_on_box) and no cap can lie are left out: the regions kept partition
  // the rest of k's box, and every zero of f in it is in one.
  struct Region {
    Box3 box;
    std::uint32_t cell;   // the cell whose box holds it
    std::uint32_t first;  // its weighers (region_weighers) in the blend's list
    std::uint32_t count;
    std::uint64_t fillers;    // bit i: weigher i is a filler (fillers count only alone)
    std::uint8_t root_faces;  // bit 2a / 2a + 1: its lo / hi face on axis a lies on the root box
    std::uint8_t jump_faces;  // same bits: beyond the face no fitted cell weighs (f may jump)
  };
  std::span<const Region> regions() const { return regions_; }
  const Region& region(std::uint32_t i) const { return regions_[i]; }
  // Cell k's regions: regions()[region_range(k).first, .second).
  std::pair<std::uint32_t, std::uint32_t> region_range(std::uint32_t k) const {
    return {region_first_[k], region_first_[k + 1]};
  }
  // The cells weighing on the region's inside: region.count of them, ascending.
  const std::uint32_t* region_weighers(const Region& r) const {
    return region_cells_.data() + r.first;
  }

  // The nearest zero of f on the ray inside region `region` (closed) with t in [tnear, tfar],
  // as intersect. Exact: the piece where g changes sign, or whose Bernstein polygon does, is
  // searched; a sign change between the region's ends always yields a hit, so two regions
  // sharing a face never both miss a zero on it. A cap (where f jumps from the fitted cells'
  // sign to a filler's, or f < 0 on a root face) is a hit with that plane's normal.
  bool intersect_region(std::span<const LeafCell> cells, std::uint32_t region,
                        const LaneRay<double>& ray, LaneHit<double>& hit) const;
  // The same hit, for a ray that region_may_hit (or region_may_hit8) has already passed: the
  // first test is not run again. It only drops rays on which no hit is possible, so both
  // entries give the same bits.
  bool intersect_region_tested(std::span<const LeafCell> cells, std::uint32_t region,
                               const LaneRay<double>& ray, LaneHit<double>& hit) const;

  // Cells whose grown box meets cell k's box (the only ones weighing on its points), ascending,
  // without k.
  std::span<const std::uint32_t> neighbors(std::uint32_t k) const;
  const Box3& grown_box(std::uint32_t k) const { return grown_[k]; }
  // Cell j's weight factor along axis a at coordinate x (its weight is the product over the
  // axes): smoothstep from 0 on its grown box's face to 1 on its inner box's.
  double ramp(std::uint32_t j, int a, double x) const {
    return detail::axis_ramp(grown_[j], inner_[j], inverse_widths_[j], a, x).value;
  }
  const Box3& inner_box(std::uint32_t k) const { return inner_[k]; }
  // 1 / the widths of cell k's ramps: lo[a] on its lo face along axis a, hi[a] on its hi face.
  const Box3& inverse_widths(std::uint32_t k) const { return inverse_widths_[k]; }
  // Where f is cell k's own quadric: k's box minus every neighbour's grown box (a box inside
  // it; empty when the bands cover the cell).
  const Box3& core_box(std::uint32_t k) const { return core_[k]; }
  // Bit 2a (lo) / 2a + 1 (hi): cell k's face on axis a lies on the root box's (the union of the
  // cells' boxes). Where the surface runs out of the root box, that face caps it: f < 0 on the
  // face is a hit (Blend::intersect), so the surface stays closed.
  unsigned root_faces(std::uint32_t k) const { return root_faces_[k]; }

  std::size_t memory_bytes() const;

 private:
  bool search_region(std::span<const LeafCell> cells, const Region& region,
                     const LaneRay<double>& ray, double t0, double t1, LaneHit<double>& hit) const;
  // Regions under construction (a run of cells'), and the vectors one cell's build reuses.
  struct RegionBuffer {
    std::vector<Region> regions;  // first: into cells
    std::vector<std::uint32_t> cells;
  };
  struct RegionScratch {
    std::vector<std::uint32_t> local, weighers;
    std::vector<std::int8_t> local_sign, signs;
    std::vector<double> coords[3];
    std::vector<std::uint64_t> cover[3];
    std::vector<std::uint64_t> run;  // two weigher masks (the run's and the next box's)
  };
  void build_regions(std::span<const LeafCell> cells);
  void cell_regions(std::span<const LeafCell> cells, std::uint32_t k, RegionScratch& scratch,
                    RegionBuffer& out) const;
  void add_region(std::span<const LeafCell> cells, std::uint32_t k, const Box3& box,
                  std::span<const std::uint32_t> local, std::span<const std::uint32_t> weighers,
                  std::span<const std::int8_t> known_signs, RegionBuffer& out) const;
  // Where cell j's weight changes form along axis a, ascending.
  std::array<double, 4> weight_planes(std::uint32_t j, int a) const {
    return {grown_[j].lo[a], inner_[j].lo[a], inner_[j].hi[a], grown_[j].hi[a]};
  }

  std::vector<Box3> grown_, inner_, core_, inverse_widths_;
  std::vector<std::uint8_t> root_faces_;
  double margin_fraction_ = kMarginFraction;
  std::vector<std::uint32_t> first_;  // CSR: neighbours of k are ids_[first_[k] .. first_[k+1])
  std::vector<std::uint32_t> ids_;
  std::vector<Region> regions_;  // cell by cell: k's are regions_[region_first_[k] .. [k+1])
  std::vector<std::uint32_t> region_first_;
  std::vector<std::uint32_t> region_cells_;
};

namespace detail {

// The weighers that count among `count` (bit i: the i-th; `fillers` marks the fillers): the
// fitted ones, or the fillers where none is fitted (fillers weigh only where no fitted cell
// does). `count` is at most 64.
inline std::uint64_t counting_weighers(std::size_t count, std::uint64_t fillers) {
  const std::uint64_t all = count >= 64 ? ~std::uint64_t(0) : (std::uint64_t(1) << count) - 1;
  return (all & ~fillers) != 0 ? all & ~fillers : all;
}

// Narrows [t0, t1] to the ray's span in the slab lo <= x <= hi (closed), given inv = 1 / d where
// d != 0 (any number where d == 0: a parallel ray is inside for all t or for none).
template <class V>
[[gnu::always_inline]] inline void clip_slab_inv(V o, V d, V inv, double lo, double hi, V& t0,
                                                 V& t1) {
  const V inf = lanes::broadcast<V>(std::numeric_limits<double>::infinity());
  const auto parallel = d == 0.0;
  const auto inside = (o >= lo) & (o <= hi);
  const V ta = (lo - o) * inv, tb = (hi - o) * inv;
  t0 =
      lanes::max(t0, lanes::select(parallel, lanes::select(inside, -inf, inf), lanes::min(ta, tb)));
  t1 =
      lanes::min(t1, lanes::select(parallel, lanes::select(inside, inf, -inf), lanes::max(ta, tb)));
}

template <class V>
[[gnu::always_inline]] inline V inverse_direction(V d) {
  return 1.0 / lanes::select(d == 0.0, lanes::broadcast<V>(1.0), d);
}

// Sheet `sheet` of the cell's local F along the ray from t = start over a length h of t, as
// a0 + a1 s + a2 s^2 for s in [0, 1] (re-centred at `start`, so the coefficients stay O(1) in
// the cell).
template <class V>
[[gnu::always_inline]] inline void ray_quadratic(const ClippedQuadric& q, const LaneRay<V>& r,
                                                 V start, V h, V& a0, V& a1, V& a2, int sheet = 0) {
  const double s = q.frame.inv_scale;
  const V lx = (r.ox + start * r.dx - q.frame.center[0]) * s;
  const V ly = (r.oy + start * r.dy - q.frame.center[1]) * s;
  const V lz = (r.oz + start * r.dz - q.frame.center[2]) * s;
  const V ux = r.dx * h * s, uy = r.dy * h * s, uz = r.dz * h * s;
  const auto& c = q.sheet(sheet).c;
  const V hx = c[0] * lx + c[1] * ly + c[2] * lz + c[3];
  const V hy = c[1] * lx + c[4] * ly + c[5] * lz + c[6];
  const V hz = c[2] * lx + c[5] * ly + c[7] * lz + c[8];
  a2 = ux * (c[0] * ux + 2 * (c[1] * uy + c[2] * uz)) + uy * (c[4] * uy + 2 * (c[5] * uz)) +
       uz * (c[7] * uz);
  a1 = 2 * (ux * hx + uy * hy + uz * hz);
  a0 = (lx * hx + ly * hy + lz * hz) + (c[3] * lx + c[6] * ly + c[8] * lz + c[9]);
}

// On F in local units (O(1) in its cell): far above its rounding (~1e-16), far below anything
// visible (1e-9 of the cell). A quadratic whose Bernstein coefficients all exceed it cannot
// vanish, and its sign at every point is certain.
inline constexpr double kBlendSignTolerance = 1e-9;

}  // namespace detail

// The first test of Blend::intersect_region, written once over the lane type (one ray, or the
// lanes of a packet, bit-identical): clips the lanes' [tnear, tfar] to the region's box into
// [t0, t1] and returns the lanes on which f may vanish there. A lane is cleared when it misses
// the box, or when every cell weighing on the region (the fitted ones, if any) has a quadric
// whose Bernstein coefficients on the span all exceed kBlendSignTolerance with one common sign:
// f, a positive combination of them, then keeps that sign (most rays that reach a region pass
// it this way). A region with a jump face keeps every lane that meets it.
namespace detail {

template <class V>
[[gnu::always_inline]] inline void clip_box_inv(const LaneRay<V>& r, const V inv[3], const Box3& b,
                                                V& t0, V& t1) {
  clip_slab_inv(r.ox, r.dx, inv[0], b.lo[0], b.hi[0], t0, t1);
  clip_slab_inv(r.oy, r.dy, inv[1], b.lo[1], b.hi[1], t0, t1);
  clip_slab_inv(r.oz, r.dz, inv[2], b.lo[2], b.hi[2], t0, t1);
}

// One sheet's part of span_range.
template <class V>
[[gnu::always_inline]] inline void sheet_span_range(const ClippedQuadric& q, const LaneRay<V>& r,
                                                    V t0, V t1, int sheet, V& lo, V& hi) {
  V a0, a1, a2;
  ray_quadratic(q, r, t0, t1 - t0, a0, a1, a2, sheet);
  const V b1 = a0 + 0.5 * a1, b2 = a0 + a1 + a2;
  lo = lanes::min(a0, lanes::min(b1, b2));
  hi = lanes::max(a0, lanes::max(b1, b2));
}

// The range of the cell's F (local units) on the span [t0, t1] from its quadratic's Bernstein
// coefficients there: [lo, hi]; a feature cell's sheets' ranges combined as F combines the
// sheets (max and min are monotone).
template <class V>
[[gnu::always_inline]] inline void span_range(const ClippedQuadric& q, const LaneRay<V>& r, V t0,
                                              V t1, V& lo, V& hi) {
  if (!q.has_sheets()) return sheet_span_range(q, r, t0, t1, 0, lo, hi);
  V low[kMaxSheets] = {}, high[kMaxSheets] = {};
  for (int k = 0; k < q.sheet_count; ++k) sheet_span_range(q, r, t0, t1, k, low[k], high[k]);
  lo = q.combine(low), hi = q.combine(high);
}

// smoothstep of u clamped to [0, 1].
template <class V>
[[gnu::always_inline]] inline V smoothstep(V u) {
  u = lanes::max(lanes::min(u, lanes::broadcast<V>(1.0)), lanes::broadcast<V>(0.0));
  return u * u * (3.0 - 2.0 * u);
}

// Where cell j's weight factor on axis a ramps on a region centred at c: not at all (`ramps`
// false: it is 1 there), or as smoothstep((x - from) * scale), 0 on j's grown face and 1 on its
// inner face (scale < 0 on the hi side). The one description of the ramps along a ray: the
// first test's bounds, the search's bounds and its polynomial. This and weight_range return by
// value: with outputs by reference, the AddressSanitizer build of the AVX-512 packet kernel
// kept an exception table, whose personality symbol check_packet_objects.sh refuses.
struct RegionRamp {
  bool ramps;
  double from, scale;
};
[[gnu::always_inline]] inline RegionRamp region_ramp(const Blend& blend, std::uint32_t j, int a,
                                                     double c) {
  const Box3& inner = blend.inner_box(j);
  if (!(c < inner.lo[a] || c > inner.hi[a])) return {false, 0, 0};
  const bool low = c < inner.lo[a];
  return {true, low ? blend.grown_box(j).lo[a] : blend.grown_box(j).hi[a],
          low ? blend.inverse_widths(j).lo[a] : -blend.inverse_widths(j).hi[a]};
}

// The range of cell j's weight on each lane's span [t0, t1] of a region centred at `center`:
// each axis ramp is monotone on the region, so its range is that of its values at the span's
// ends. Times a weigher's value range, the bounds of its term w_j G_j (w_j >= 0): the first
// test's and the search's bounds of g.
template <class V>
struct WeightRange {
  V min, max;
};
template <class V>
[[gnu::always_inline]] inline WeightRange<V> weight_range(const Blend& blend, std::uint32_t j,
                                                          const double center[3], const V o[3],
                                                          const V d[3], V t0, V t1) {
  WeightRange<V> w{lanes::broadcast<V>(1.0), lanes::broadcast<V>(1.0)};
  for (int a = 0; a < 3; ++a) {
    const RegionRamp ramp = region_ramp(blend, j, a, center[a]);
    if (!ramp.ramps) continue;  // factor 1
    const V r0 = smoothstep<V>((o[a] + t0 * d[a] - ramp.from) * ramp.scale);
    const V r1 = smoothstep<V>((o[a] + t1 * d[a] - ramp.from) * ramp.scale);
    w.min = w.min * lanes::min(r0, r1), w.max = w.max * lanes::max(r0, r1);
  }
  return w;
}

// Bounds of g on a span, summed term by term (g = sum_j w_j G_j, w_j >= 0), and `size`, the sum
// of the terms' value magnitudes: the scale of g's rounding. The first test's and the search's
// bounds of g, one arithmetic. By value, as weight_range.
template <class V>
struct TermBounds {
  V lower, upper, size;
};
// `b` plus the term whose weight ranges over `w` and whose G over [lo, hi] (normalized units).
template <class V>
[[gnu::always_inline]] inline TermBounds<V> add_term(TermBounds<V> b, WeightRange<V> w, V lo,
                                                     V hi) {
  return {b.lower + lanes::select(lo >= 0.0, w.min * lo, w.max * lo),
          b.upper + lanes::select(hi >= 0.0, w.max * hi, w.min * hi),
          b.size + lanes::max(lanes::abs(lo), lanes::abs(hi))};
}
// Where the bounds keep g > 0 (or < 0) far beyond the rounding of its terms.
template <class V>
[[gnu::always_inline]] inline auto keeps_positive(TermBounds<V> b) {
  return b.lower > 1e-9 * b.size;
}
template <class V>
[[gnu::always_inline]] inline auto keeps_negative(TermBounds<V> b) {
  return b.upper < -(1e-9 * b.size);
}

}  // namespace detail

template <class V>
[[gnu::always_inline]] inline lanes::Mask<V> region_may_hit(const Blend& blend,
                                                            const LeafCell* cells,
                                                            std::uint32_t region,
                                                            const LaneRay<V>& r,
                                                            lanes::Mask<V> live, V& t0, V& t1) {
  const Blend::Region& g = blend.region(region);
  const V inv[3] = {detail::inverse_direction(r.dx), detail::inverse_direction(r.dy),
                    detail::inverse_direction(r.dz)};
  t0 = r.tnear, t1 = r.tfar;
  detail::clip_box_inv(r, inv, g.box, t0, t1);
  const lanes::Mask<V> moving = (r.dx != 0.0) | (r.dy != 0.0) | (r.dz != 0.0);
  live = live & moving & (t0 <= t1);
  if (!lanes::any(live) || g.jump_faces != 0) return live;
  // Lanes on which every weigher's F keeps that strict sign (beyond kBlendSignTolerance), or
  // bounds of g keep it: each term w_j G_j lies between its weight's bounds (each axis ramp is
  // monotone on the region, so its range is that of its values at the span's ends) times its
  // quadratic's Bernstein bounds, and the sum's bounds far beyond their rounding. The bounds
  // are computed only when the strict signs leave a lane undecided.
  lanes::Mask<V> positive = live, negative = live;
  const std::uint32_t* id = blend.region_weighers(g);
  const std::uint64_t weighing = detail::counting_weighers(g.count, g.fillers);
  // The ranges of the first weighers, kept for the bounds.
  constexpr int kKept = 16;
  V kept_lo[kKept], kept_hi[kKept];
  int kept = 0;
  for (std::uint64_t m = weighing; m != 0 && lanes::any(positive | negative); m &= m - 1) {
    V lo, hi;
    detail::span_range(cells[id[__builtin_ctzll(m)]].surface, r, t0, t1, lo, hi);
    positive = positive & (lo >= detail::kBlendSignTolerance);
    negative = negative & (hi <= -detail::kBlendSignTolerance);
    if (kept < kKept) kept_lo[kept] = lo, kept_hi[kept] = hi, ++kept;
  }
  const lanes::Mask<V> strict = g.root_faces != 0 ? positive : positive | negative;
  if (!lanes::any(live & lanes::negate(strict))) return live & lanes::negate(strict);
  const V o[3] = {r.ox, r.oy, r.oz}, d[3] = {r.dx, r.dy, r.dz};
  const double center[3] = {0.5 * g.box.lo[0] + 0.5 * g.box.hi[0],
                            0.5 * g.box.lo[1] + 0.5 * g.box.hi[1],
                            0.5 * g.box.lo[2] + 0.5 * g.box.hi[2]};
  const V zero = lanes::broadcast<V>(0.0);
  detail::TermBounds<V> bounds{zero, zero, zero};
  int visited = 0;
  for (std::uint64_t m = weighing; m != 0; m &= m - 1, ++visited) {
    const std::uint32_t j = id[__builtin_ctzll(m)];
    const ClippedQuadric& q = cells[j].surface;
    V lo, hi;
    if (visited < kept)
      lo = kept_lo[visited], hi = kept_hi[visited];
    else
      detail::span_range(q, r, t0, t1, lo, hi);
    const double scale = 1 / q.frame.inv_scale;
    lo = lo * scale, hi = hi * scale;
    bounds = detail::add_term(bounds, detail::weight_range(blend, j, center, o, d, t0, t1), lo, hi);
  }
  positive = positive | (live & detail::keeps_positive(bounds));
  negative = negative | (live & detail::keeps_negative(bounds));
  // A region on the root box's boundary caps f < 0 on its root faces: a negative span may hit.
  if (g.root_faces != 0) return live & lanes::negate(positive);
  return live & lanes::negate(positive | negative);
}

}  // namespace quadrics::core
