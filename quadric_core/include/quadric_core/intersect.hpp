#pragma once
// The one ray / clipped-quadric intersection kernel, shared by the Embree callbacks, the kD-tree
// reference tracer, the polygonizer and the kernel tests, in three forms of one template:
// intersect_lanes (any lane type), intersect_ray (one ray) and intersect_packet8 (eight lanes,
// intersect_packet.hpp).
//
// It is header-inline, allocation-free and written once over a lane type (lane_math.hpp): the
// scalar form serves single rays, and intersect_packet.hpp runs the same template on eight lanes
// at a time with AVX-512, AVX2 or SSE2. Most calls are misses (Embree's float boxes are looser
// than the kernel's), so it exits after the slab test or the discriminant when no lane is left,
// and computes the gradient and u, v only when some lane has a root. The arithmetic per lane is
// one fixed double-precision sequence whatever the lane count (the project builds with
// -ffp-contract=off: no FMA contraction), so 1-, 4-, 8- and 16-wide queries return
// bit-identical hits.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>

#include "quadric_core/clipped_quadric.hpp"
#include "quadric_core/lane_math.hpp"
#include "quadric_core/vecmath.hpp"

namespace quadrics::core {

struct QuadricHit {
  double t = 0;
  // Gradient of F at the hit in model (normalized) coordinates, unnormalized and oriented as
  // F's gradient (the fits orient it outward), never flipped toward the ray.
  Vec3 gradient = Vec3::Zero();
  // Surface parameterization, both in [0, 1]: the hit's position in the cell box, on the two
  // box axes orthogonal to the gradient's dominant axis k, taken cyclically:
  //   u = (p[(k+1)%3] - lo) / extent,   v = (p[(k+2)%3] - lo) / extent.
  // It is the planar projection of the hit onto the box face the surface faces most, so it is
  // continuous across the cell wherever the dominant axis does not change.
  double u = 0, v = 0;
};

// Tolerance at box faces, in model units: a root counts as inside the box when its point is
// within `box_face_tolerance(box)` of it. Why: two cells sharing a face clip the ray at
// bit-identical t (same split value, same ray), but each computes its root in its own local
// frame, so a surface point exactly on the shared face can round to "just outside" in both
// cells and leave a one-pixel crack. The pad is relative (1e-9 of the box's largest extent) plus
// a few ulps of the coordinates' magnitude (8 eps * max |coordinate|, for rounding in o + t d),
// i.e. ~1e6 times the root's rounding error and ~1e6 times smaller than anything visible: a
// surface only pokes out of its box by a billionth of the cell, so there is no popping (the
// thesis's large epsilon showed surface parts outside the cell).
inline constexpr double kBoxFaceRelativeTolerance = 1e-9;
inline constexpr double kBoxFaceUlpTolerance = 8 * std::numeric_limits<double>::epsilon();

inline double box_face_tolerance(const Box3& b) {
  const double extent = b.largest_extent();
  double magnitude = 0;
  for (int i = 0; i < 3; ++i)
    magnitude = std::max(magnitude, std::max(std::abs(b.lo[i]), std::abs(b.hi[i])));
  return kBoxFaceRelativeTolerance * extent + kBoxFaceUlpTolerance * magnitude;
}

// A ray, or the lanes of a packet of rays, in model normalized coordinates (the direction need
// not be unit length), with the t interval searched. V is double or a lanes:: vector.
template <class V>
struct LaneRay {
  V ox, oy, oz, dx, dy, dz, tnear, tfar;
};

// What the kernel reports per lane, as QuadricHit.
template <class V>
struct LaneHit {
  V t, gx, gy, gz, u, v;
};

// The cell's box grown by box_face_tolerance on every side: the only box the kernel tests
// against. CellSet precomputes it once per cell.
inline Box3 padded_box(const Box3& b) { return b.grown(box_face_tolerance(b)); }

namespace detail {

// Narrows [t0, t1] to the ray's span inside the slab lo <= x <= hi (closed). A ray parallel to
// the slab is inside for all t or for none; no division by zero is evaluated.
template <class V>
[[gnu::always_inline]] inline void clip_slab(V o, V d, double lo, double hi, V& t0, V& t1) {
  const V inf = lanes::broadcast<V>(std::numeric_limits<double>::infinity());
  const auto parallel = d == 0.0;
  const V inv = 1.0 / lanes::select(parallel, lanes::broadcast<V>(1.0), d);
  const V ta = (lo - o) * inv;
  const V tb = (hi - o) * inv;
  const auto inside = (o >= lo) & (o <= hi);
  const V tmin = lanes::select(parallel, lanes::select(inside, -inf, inf), lanes::min(ta, tb));
  const V tmax = lanes::select(parallel, lanes::select(inside, inf, -inf), lanes::max(ta, tb));
  t0 = lanes::max(t0, tmin);
  t1 = lanes::min(t1, tmax);
}

template <class V>
[[gnu::always_inline]] inline V unit_coordinate(V p, double lo, double extent) {
  const V x = (p - lo) / (extent > 0 ? extent : 1.0);
  return lanes::min(lanes::max(x, lanes::broadcast<V>(0.0)), lanes::broadcast<V>(1.0));
}

// QuadricHit::u, v of the point p with gradient g in `box`.
template <class V>
[[gnu::always_inline]] inline void box_uv(const Box3& box, V px, V py, V pz, V gx, V gy, V gz, V& u,
                                          V& v) {
  using lanes::select;
  const V b0 = unit_coordinate(px, box.lo[0], box.extent(0));
  const V b1 = unit_coordinate(py, box.lo[1], box.extent(1));
  const V b2 = unit_coordinate(pz, box.lo[2], box.extent(2));
  const V ax = lanes::abs(gx), ay = lanes::abs(gy), az = lanes::abs(gz);
  const auto x_dominant = (ax >= ay) & (ax >= az);
  const auto y_dominant = ay >= az;  // consulted only where x is not dominant
  u = select(x_dominant, b1, select(y_dominant, b2, b0));
  v = select(x_dominant, b2, select(y_dominant, b0, b1));
}

}  // namespace detail

// First half of the kernel, cheap (no quadric work): clips [tnear, tfar] to the padded box
// (closed slab test) into [t0, t1]. Lanes that miss the box or do not move are cleared in the
// returned mask; for them intersect_lanes reports a miss too.
template <class V>
[[gnu::always_inline]] inline lanes::Mask<V> clip_to_padded_box(const Box3& box,
                                                                const LaneRay<V>& r, V& t0, V& t1) {
  t0 = r.tnear, t1 = r.tfar;
  detail::clip_slab(r.ox, r.dx, box.lo[0], box.hi[0], t0, t1);
  detail::clip_slab(r.oy, r.dy, box.lo[1], box.hi[1], t0, t1);
  detail::clip_slab(r.oz, r.dz, box.lo[2], box.hi[2], t0, t1);
  const auto moving = (r.dx != 0.0) | (r.dy != 0.0) | (r.dz != 0.0);
  return moving & (t0 <= t1);
}

namespace detail {

// The ray re-centred at the middle tm of its span [t0, t1] and mapped into the cell's
// LocalFrame: local origin l (O(1) however far the camera is) and direction u, t unchanged.
template <class V>
struct LocalRay {
  V tm, mx, my, mz;  // the span's middle, and its point in model coordinates
  V lx, ly, lz, ux, uy, uz;
};

template <class V>
[[gnu::always_inline]] inline LocalRay<V> local_ray(const ClippedQuadric& cell, const LaneRay<V>& r,
                                                    V t0, V t1) {
  LocalRay<V> l;
  l.tm = 0.5 * t0 + 0.5 * t1;  // finite: a moving ray leaves the box
  l.mx = r.ox + l.tm * r.dx, l.my = r.oy + l.tm * r.dy, l.mz = r.oz + l.tm * r.dz;
  const double s = cell.frame.inv_scale;
  l.lx = (l.mx - cell.frame.center[0]) * s;
  l.ly = (l.my - cell.frame.center[1]) * s;
  l.lz = (l.mz - cell.frame.center[2]) * s;
  l.ux = r.dx * s, l.uy = r.dy * s, l.uz = r.dz * s;
  return l;
}

// The quadric c along the local ray as A dt^2 + B dt + C (dt = t - tm).
template <class V>
[[gnu::always_inline]] inline void ray_coefficients(const std::array<double, 10>& c,
                                                    const LocalRay<V>& l, V& A, V& B, V& C) {
  // Half the gradient at the local origin: M3 o + m.
  const V hx = c[0] * l.lx + c[1] * l.ly + c[2] * l.lz + c[3];
  const V hy = c[1] * l.lx + c[4] * l.ly + c[5] * l.lz + c[6];
  const V hz = c[2] * l.lx + c[5] * l.ly + c[7] * l.lz + c[8];
  A = l.ux * (c[0] * l.ux + 2 * (c[1] * l.uy + c[2] * l.uz)) +
      l.uy * (c[4] * l.uy + 2 * (c[5] * l.uz)) + l.uz * (c[7] * l.uz);
  B = 2 * (l.ux * hx + l.uy * hy + l.uz * hz);
  // o^T M3 o + 2 m.o + j = o.(M3 o + m) + m.o + j
  C = (l.lx * hx + l.ly * hy + l.lz * hz) + (c[3] * l.lx + c[6] * l.ly + c[8] * l.lz + c[9]);
}

// Gradient of c at the local point p: 2 (M3 p + m) in local coordinates, times inv_scale s in
// model ones.
template <class V>
[[gnu::always_inline]] inline void local_gradient_at(const std::array<double, 10>& c, double s,
                                                     V px, V py, V pz, V& gx, V& gy, V& gz) {
  gx = 2 * s * (c[0] * px + c[1] * py + c[2] * pz + c[3]);
  gy = 2 * s * (c[1] * px + c[4] * py + c[5] * pz + c[6]);
  gz = 2 * s * (c[2] * px + c[5] * py + c[7] * pz + c[8]);
}

// The single-sheet body of intersect_quadric_on_span.
template <class V>
[[gnu::always_inline]] inline lanes::Mask<V> intersect_one_sheet(const ClippedQuadric& cell,
                                                                 const LaneRay<V>& r, V t0, V t1,
                                                                 lanes::Mask<V> live,
                                                                 LaneHit<V>& hit) {
  using lanes::select;
  const V inf = lanes::broadcast<V>(std::numeric_limits<double>::infinity());
  const LocalRay<V> l = local_ray(cell, r, t0, t1);
  const V tm = l.tm;
  V A, B, C;
  ray_coefficients(cell.quadric.c, l, A, B, C);

  const V D = B * B - 4 * A * C;
  live = live & (D >= 0.0);
  if (!lanes::any(live)) return live;
  const V root_d = lanes::sqrt(select(live, D, lanes::broadcast<V>(0.0)));
  const V q = -0.5 * (B + select(B >= 0, root_d, -root_d));
  const V r_a = select(A != 0.0, q / A, inf);
  const V r_b = select(q != 0.0, C / q, inf);
  const V dt_near = lanes::min(r_a, r_b);
  const V dt_far = lanes::max(r_a, r_b);
  const V t_near = tm + dt_near;
  const V t_far = tm + dt_far;
  const auto near_ok = (t_near >= t0) & (t_near <= t1);
  const auto far_ok = (t_far >= t0) & (t_far <= t1);
  live = live & (near_ok | far_ok);
  if (!lanes::any(live)) return live;
  const V dt = select(near_ok, dt_near, dt_far);

  V gx, gy, gz;
  local_gradient_at(cell.quadric.c, cell.frame.inv_scale, l.lx + dt * l.ux, l.ly + dt * l.uy,
                    l.lz + dt * l.uz, gx, gy, gz);
  hit.t = tm + dt;
  hit.gx = gx, hit.gy = gy, hit.gz = gz;
  detail::box_uv(cell.box, l.mx + dt * r.dx, l.my + dt * r.dy, l.mz + dt * r.dz, gx, gy, gz, hit.u,
                 hit.v);
  return live;
}

// On a feature cell's sheets in local units (O(1) in the cell): a root of one sheet lies on F's
// zero set when F, with that sheet's value taken as exactly 0, is within this of 0. Far above
// the rounding of the other sheets' values (~1e-16), far below anything visible.
inline constexpr double kSheetTolerance = 1e-12;

// The multi-sheet body of intersect_quadric_on_span (a sharp-feature cell): F = outer(F_0,
// inner(F_1..)) changes sign only where one sheet does, so its first zero on the span is the
// nearest root of any sheet at which the combination, with that sheet at 0, is 0 (the sheet
// owns F there: for max, every other sheet is <= 0 at that point; for min, >= 0). Each sheet's
// roots come from the same re-centred quadratic as the single-sheet kernel's; the gradient is
// the owning sheet's.
template <class V>
[[gnu::always_inline]] inline lanes::Mask<V> intersect_sheets(const ClippedQuadric& cell,
                                                              const LaneRay<V>& r, V t0, V t1,
                                                              lanes::Mask<V> live,
                                                              LaneHit<V>& hit) {
  using lanes::select;
  const V inf = lanes::broadcast<V>(std::numeric_limits<double>::infinity());
  const int n = cell.sheet_count;
  const LocalRay<V> l = local_ray(cell, r, t0, t1);
  const V tm = l.tm;
  V A[kMaxSheets], B[kMaxSheets], C[kMaxSheets];
  for (int k = 0; k < n; ++k) ray_coefficients(cell.sheet(k).c, l, A[k], B[k], C[k]);
  V best = inf, owner = lanes::broadcast<V>(-1.0);
  for (int k = 0; k < n; ++k) {
    const V D = B[k] * B[k] - 4 * A[k] * C[k];
    const auto real = live & (D >= 0.0);
    if (!lanes::any(real)) continue;
    const V root_d = lanes::sqrt(select(real, D, lanes::broadcast<V>(0.0)));
    const V q = -0.5 * (B[k] + select(B[k] >= 0, root_d, -root_d));
    const V roots[2] = {select(A[k] != 0.0, q / A[k], inf), select(q != 0.0, C[k] / q, inf)};
    for (const V dt : roots) {
      const V t = tm + dt;
      const auto candidate = real & (t >= t0) & (t <= t1) & (dt < best);
      if (!lanes::any(candidate)) continue;
      V v[kMaxSheets] = {};
      for (int j = 0; j < n; ++j)
        v[j] = j == k ? lanes::broadcast<V>(0.0) : (A[j] * dt + B[j]) * dt + C[j];
      const auto owns = candidate & (lanes::abs(cell.combine(v)) <= kSheetTolerance);
      best = select(owns, dt, best);
      owner = select(owns, lanes::broadcast<V>(double(k)), owner);
    }
  }
  live = live & (owner >= 0.0);
  if (!lanes::any(live)) return live;
  const V dt = best;
  const V px = l.lx + dt * l.ux, py = l.ly + dt * l.uy, pz = l.lz + dt * l.uz;
  V gx = lanes::broadcast<V>(0.0), gy = gx, gz = gx;
  for (int k = 0; k < n; ++k) {
    V sx, sy, sz;
    local_gradient_at(cell.sheet(k).c, cell.frame.inv_scale, px, py, pz, sx, sy, sz);
    const auto mine = owner == double(k);
    gx = select(mine, sx, gx), gy = select(mine, sy, gy), gz = select(mine, sz, gz);
  }
  hit.t = tm + dt;
  hit.gx = gx, hit.gy = gy, hit.gz = gz;
  detail::box_uv(cell.box, l.mx + dt * r.dx, l.my + dt * r.dy, l.mz + dt * r.dz, gx, gy, gz, hit.u,
                 hit.v);
  return live;
}

}  // namespace detail

// Second half of the kernel: the cell's roots on the span [t0, t1] of the lanes in `live`
// (clip_to_padded_box's mask, possibly narrowed by the caller). Returns the lanes that hit; the
// gradient and u, v are only computed when some lane has an accepted root. A sharp-feature
// cell takes the multi-sheet path (one branch per cell, the same for every lane).
template <class V>
[[gnu::always_inline]] inline lanes::Mask<V> intersect_quadric_on_span(const ClippedQuadric& cell,
                                                                       const LaneRay<V>& r, V t0,
                                                                       V t1, lanes::Mask<V> live,
                                                                       LaneHit<V>& hit) {
  if (cell.has_sheets()) return detail::intersect_sheets(cell, r, t0, t1, live, hit);
  return detail::intersect_one_sheet(cell, r, t0, t1, live, hit);
}

// The kernel, on one ray (V = double) or on the lanes of a packet (V a lanes:: vector):
// whether the ray hits the cell's quadric at some t in [tnear, tfar] whose point lies in the
// cell's box (within box_face_tolerance). `hit` holds the lanes that hit; other lanes of it
// are unspecified. Every lane runs the same arithmetic as the scalar form, so a packet's lane
// is bit-identical to the single ray.
//
// Method: clip [tnear, tfar] to the padded box (slab test; when every lane misses, exit before
// any quadric work), re-center the ray at the middle of that span and map it into the cell's
// LocalFrame (origin (o - center) * inv_scale, direction d * inv_scale, so t is unchanged). The
// local origin is then O(1) however far the camera is, so A t^2 + B t + C (A = d^T M d,
// B = 2 d^T M o, C = o^T M o in homogeneous form) is well conditioned. Roots by the stable
// formula q = -(B + sign(B) sqrt(D)) / 2, t = C/q and q/A: C/q is the root that stays accurate
// as A -> 0 and tends to the linear root -C/B, while q/A runs off to infinity (and is discarded
// by the span test), so the linear case needs no threshold on A: only an exact A == 0 (or
// q == 0) gives +inf for that root instead of the quotient (the division is evaluated in every
// lane and its inf or NaN discarded: no trap, IEEE). D < 0 is a miss. The nearer root inside the
// span wins, else the farther one.
template <class V>
[[gnu::always_inline]] inline lanes::Mask<V> intersect_lanes(const Box3& padded,
                                                             const ClippedQuadric& cell,
                                                             const LaneRay<V>& ray,
                                                             LaneHit<V>& hit) {
  V t0, t1;
  const lanes::Mask<V> live = clip_to_padded_box(padded, ray, t0, t1);
  if (!lanes::any(live)) return live;
  return intersect_quadric_on_span(cell, ray, t0, t1, live, hit);
}

// The kernel on one ray (model normalized coordinates), with the cell's padded box given
// (CellSet::padded_boxes) or computed: the nearest hit with t in [tnear, tfar].
inline std::optional<QuadricHit> intersect_ray(const Box3& padded, const ClippedQuadric& cell,
                                               const Ray& ray, double tnear, double tfar) {
  const LaneRay<double> r{ray.origin[0],    ray.origin[1],    ray.origin[2], ray.direction[0],
                          ray.direction[1], ray.direction[2], tnear,         tfar};
  LaneHit<double> h;
  if (!intersect_lanes(padded, cell, r, h)) return std::nullopt;
  return QuadricHit{h.t, {h.gx, h.gy, h.gz}, h.u, h.v};
}

inline std::optional<QuadricHit> intersect_ray(const ClippedQuadric& cell, const Ray& ray,
                                               double tnear, double tfar) {
  return intersect_ray(padded_box(cell.box), cell, ray, tnear, tfar);
}

}  // namespace quadrics::core
