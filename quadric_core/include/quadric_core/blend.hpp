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
// g = sum_j w_j G_j (whose zeros are f's) is a polynomial of degree <= 11 along a ray between
// the planes where some weight changes form, and its roots are found exactly from its Bernstein
// coefficients (see intersect).
//
// Every value is a function of the point alone: the cells covering p are summed in increasing
// index order, whichever cell asks, so f on a face shared by two cells is bit-identical from
// both sides and a ray crossing the surface at a face is hit by one of them.
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "quadric_core/clipped_quadric.hpp"
#include "quadric_core/intersect.hpp"

namespace quadrics::core {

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
  // Exact: every piece where g changes sign, or whose Bernstein polygon does, is searched; a
  // sign change between two consecutive breakpoints always yields a hit. A cap (where f jumps
  // to a filler's sign, or f < 0 on a root face) is a hit with that plane's normal.
  bool intersect(std::span<const LeafCell> cells, std::uint32_t k, const LaneRay<double>& ray,
                 LaneHit<double>& hit) const;
  // The same hit, for a ray that blend_may_hit (or blend_may_hit8) has already passed for cell
  // k: the first test is not run again. It only drops rays on which no hit is possible, so
  // both entries give the same bits.
  bool intersect_tested(std::span<const LeafCell> cells, std::uint32_t k,
                        const LaneRay<double>& ray, LaneHit<double>& hit) const;

  // Cells whose grown box meets cell k's box (the only ones weighing on its points), ascending,
  // without k.
  std::span<const std::uint32_t> neighbors(std::uint32_t k) const;
  const Box3& grown_box(std::uint32_t k) const { return grown_[k]; }
  const Box3& inner_box(std::uint32_t k) const { return inner_[k]; }
  // Where f is cell k's own quadric: k's box minus every neighbour's grown box (a box inside
  // it; empty when the bands cover the cell).
  const Box3& core_box(std::uint32_t k) const { return core_[k]; }
  // Bit 2a (lo) / 2a + 1 (hi): cell k's face on axis a lies on the root box's (the union of the
  // cells' boxes). Where the surface runs out of the root box, that face caps it: f < 0 on the
  // face is a hit (Blend::intersect), so the surface stays closed.
  unsigned root_faces(std::uint32_t k) const { return root_faces_[k]; }

  std::size_t memory_bytes() const;

 private:
  bool intersect_span(std::span<const LeafCell> cells, std::uint32_t k, const LaneRay<double>& ray,
                      LaneHit<double>& hit, int depth, bool tested) const;
  void build_plane_tables(std::span<const LeafCell> cells);
  // Where cell j's weight changes form along axis a, ascending.
  std::array<double, 4> weight_planes(std::uint32_t j, int a) const {
    return {grown_[j].lo[a], inner_[j].lo[a], inner_[j].hi[a], grown_[j].hi[a]};
  }

  std::vector<Box3> grown_, inner_, core_;
  std::vector<std::uint8_t> root_faces_;
  double margin_fraction_ = kMarginFraction;
  std::vector<std::uint32_t> first_;  // CSR: neighbours of k are ids_[first_[k] .. first_[k+1])
  std::vector<std::uint32_t> ids_;
  // Per axis, CSR over the cells like ids_: the distinct coordinates inside k's (closed) box of
  // the planes where the weight of k or of a neighbour changes form, ascending, each with the
  // cells it belongs to (bit l: the l-th of k and its neighbours in ascending order). The band
  // search reads a ray's breaks from them instead of from every candidate's four planes. A
  // cell with more than 64 such cells has none (plane_tabled_ 0) and takes the planes from its
  // candidates.
  struct PlaneEntry {
    double coord;
    std::uint64_t owners;
  };
  std::vector<std::uint32_t> plane_first_[3];
  std::vector<PlaneEntry> planes_[3];
  std::vector<std::uint8_t> plane_tabled_;
};

namespace detail {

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

// The first test of Blend::intersect, written once over the lane type (one ray, or the lanes of
// a packet, bit-identical): clips the lanes' [tnear, tfar] to cell k's box into [t0, t1] and
// returns the lanes on which f may vanish there. A lane is cleared when it misses the box, or
// when every cell whose grown box its span meets has a quadric whose Bernstein coefficients on
// that part of the span all exceed kBlendSignTolerance with one common sign: f, a positive
// combination of them, then keeps that sign (most rays that reach a cell pass it this way).
namespace detail {

template <class V>
[[gnu::always_inline]] inline void clip_box_inv(const LaneRay<V>& r, const V inv[3], const Box3& b,
                                                V& t0, V& t1) {
  clip_slab_inv(r.ox, r.dx, inv[0], b.lo[0], b.hi[0], t0, t1);
  clip_slab_inv(r.oy, r.dy, inv[1], b.lo[1], b.hi[1], t0, t1);
  clip_slab_inv(r.oz, r.dz, inv[2], b.lo[2], b.hi[2], t0, t1);
}

// One cell j of blend_may_hit: clears from `positive` / `negative` the lanes whose span meets
// j's grown box where j's quadric is not strictly of that sign.
template <class V>
[[gnu::always_inline]] inline void strict_sign_of_cell(const Box3& grown, const ClippedQuadric& q,
                                                       const LaneRay<V>& r, const V inv[3], V t0,
                                                       V t1, lanes::Mask<V> live,
                                                       lanes::Mask<V>& positive,
                                                       lanes::Mask<V>& negative) {
  V a = t0, c = t1;
  clip_box_inv(r, inv, grown, a, c);
  const lanes::Mask<V> meets = live & (a <= c);
  if (!lanes::any(meets)) return;
  constexpr double tau = kBlendSignTolerance;
  lanes::Mask<V> above, below;
  if (!q.has_sheets()) {
    V a0, a1, a2;
    ray_quadratic(q, r, a, c - a, a0, a1, a2);
    const V b1 = a0 + 0.5 * a1, b2 = a0 + a1 + a2;
    above = (a0 >= tau) & (b1 >= tau) & (b2 >= tau);
    below = (a0 <= -tau) & (b1 <= -tau) & (b2 <= -tau);
  } else {
    // Each sheet's strict sign (+1, -1, or 0: may vanish), combined as F combines the sheets.
    V sign[kMaxSheets] = {};
    for (int k = 0; k < q.sheet_count; ++k) {
      V a0, a1, a2;
      ray_quadratic(q, r, a, c - a, a0, a1, a2, k);
      const V b1 = a0 + 0.5 * a1, b2 = a0 + a1 + a2;
      const lanes::Mask<V> up = (a0 >= tau) & (b1 >= tau) & (b2 >= tau);
      const lanes::Mask<V> down = (a0 <= -tau) & (b1 <= -tau) & (b2 <= -tau);
      sign[k] =
          lanes::select(up, lanes::broadcast<V>(1.0),
                        lanes::select(down, lanes::broadcast<V>(-1.0), lanes::broadcast<V>(0.0)));
    }
    const V combined = q.combine(sign);
    above = combined == 1.0, below = combined == -1.0;
  }
  positive = positive & (lanes::negate(meets) | above);
  negative = negative & (lanes::negate(meets) | below);
}

}  // namespace detail

// The first test of Blend::intersect, written once over the lane type (one ray, or the lanes of
// a packet, bit-identical): clips the lanes' [tnear, tfar] to cell k's box into [t0, t1] and
// returns the lanes on which f may vanish there. A lane is cleared when it misses the box, or
// when every cell whose grown box its span meets has a quadric whose Bernstein coefficients on
// that part of the span all exceed kBlendSignTolerance with one common sign: f, a positive
// combination of them, then keeps that sign (most rays that reach a cell pass it this way).
template <class V>
[[gnu::always_inline]] inline lanes::Mask<V> blend_may_hit(const Blend& blend,
                                                           const LeafCell* cells, std::uint32_t k,
                                                           const LaneRay<V>& r, lanes::Mask<V> live,
                                                           V& t0, V& t1) {
  const V inv[3] = {detail::inverse_direction(r.dx), detail::inverse_direction(r.dy),
                    detail::inverse_direction(r.dz)};
  t0 = r.tnear, t1 = r.tfar;
  detail::clip_box_inv(r, inv, cells[k].surface.box, t0, t1);
  const lanes::Mask<V> moving = (r.dx != 0.0) | (r.dy != 0.0) | (r.dz != 0.0);
  live = live & moving & (t0 <= t1);
  if (!lanes::any(live)) return live;
  // Lanes on which every cell met so far is strictly of that sign.
  lanes::Mask<V> positive = live, negative = live;
  detail::strict_sign_of_cell(blend.grown_box(k), cells[k].surface, r, inv, t0, t1, live, positive,
                              negative);
  const std::span<const std::uint32_t> ids = blend.neighbors(k);
  const std::uint32_t* id = ids.data();
  const std::size_t count = ids.size();
  for (std::size_t i = 0; i < count && lanes::any(positive | negative); ++i)
    detail::strict_sign_of_cell(blend.grown_box(id[i]), cells[id[i]].surface, r, inv, t0, t1, live,
                                positive, negative);
  // A cell on the root box's boundary caps f < 0 on its root faces: a negative span may hit.
  if (blend.root_faces(k) != 0) return live & lanes::negate(positive);
  return live & lanes::negate(positive | negative);
}

}  // namespace quadrics::core
