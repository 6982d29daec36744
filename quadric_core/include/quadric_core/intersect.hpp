#pragma once
// The one ray / clipped-quadric intersection kernel, shared by the Embree callbacks, the kD-tree
// reference tracer, the polygonizer's tests and the kernel tests.
//
// It is header-inline and allocation-free: the packet callbacks call it once per active lane.
// Most calls are misses (Embree's float boxes are looser than the kernel's), so it exits after
// the slab test or the discriminant, and computes the gradient and u, v only for the accepted
// root. The arithmetic is the same double-precision sequence whatever the lane count (the
// project compiles ISO C++20: no FMA contraction), so 1-, 4-, 8- and 16-wide queries return
// bit-identical hits.
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "quadric_core/leaf_cell.hpp"
#include "quadric_core/ray.hpp"

namespace quadrics {

struct QuadricHit {
  double t = 0;
  // Gradient of F at the hit in model (normalized) coordinates, unnormalized and oriented as
  // F's gradient (the fits orient it outward), never flipped toward the ray.
  std::array<double, 3> gradient{0, 0, 0};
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
  const double extent = std::max(std::max(b.extent(0), b.extent(1)), b.extent(2));
  double magnitude = 0;
  for (int i = 0; i < 3; ++i)
    magnitude = std::max(magnitude, std::max(std::abs(b.lo[i]), std::abs(b.hi[i])));
  return kBoxFaceRelativeTolerance * extent + kBoxFaceUlpTolerance * magnitude;
}

namespace detail {

// Narrows [t0, t1] to the ray's span inside the slab lo <= x <= hi (closed). A ray parallel to
// the slab is inside for all t or for none; no division by zero is evaluated.
inline void clip_slab(double o, double d, double lo, double hi, double& t0, double& t1) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  const bool parallel = d == 0.0;
  const double inv = 1.0 / (parallel ? 1.0 : d);
  const double ta = (lo - o) * inv;
  const double tb = (hi - o) * inv;
  const bool inside = (o >= lo) & (o <= hi);
  const double tmin = parallel ? (inside ? -inf : inf) : std::min(ta, tb);
  const double tmax = parallel ? (inside ? inf : -inf) : std::max(ta, tb);
  t0 = std::max(t0, tmin);
  t1 = std::min(t1, tmax);
}

inline double unit_coordinate(double p, double lo, double extent) {
  const double x = (p - lo) / (extent > 0 ? extent : 1.0);
  return std::min(std::max(x, 0.0), 1.0);
}

}  // namespace detail

// The cell's box grown by box_face_tolerance on every side: the only box the kernel tests
// against. Callers that run many rays against the same cells precompute it once per cell.
struct PaddedBox {
  double lo[3], hi[3];
};

inline PaddedBox padded_box(const Box3& b) {
  const double pad = box_face_tolerance(b);
  return {{b.lo[0] - pad, b.lo[1] - pad, b.lo[2] - pad},
          {b.hi[0] + pad, b.hi[1] + pad, b.hi[2] + pad}};
}

// First half of the kernel, cheap (no quadric work): clips [tnear, tfar] to the padded box
// (closed slab test) into [t0, t1]. Returns false when the ray misses the box or does not move,
// in which case intersect_clipped_lane reports a miss too.
[[gnu::always_inline]] inline bool clip_to_padded_box(const PaddedBox& box, double ox, double oy,
                                                      double oz, double dx, double dy, double dz,
                                                      double tnear, double tfar, double& t0,
                                                      double& t1) {
  t0 = tnear, t1 = tfar;
  detail::clip_slab(ox, dx, box.lo[0], box.hi[0], t0, t1);
  detail::clip_slab(oy, dy, box.lo[1], box.hi[1], t0, t1);
  detail::clip_slab(oz, dz, box.lo[2], box.hi[2], t0, t1);
  const bool moving = (dx != 0.0) | (dy != 0.0) | (dz != 0.0);
  return moving & (t0 <= t1);
}

// Second half of the kernel: the quadric's roots on the span [t0, t1] that clip_to_padded_box
// returned (true). The gradient and u, v are only computed for the accepted root.
[[gnu::always_inline]] inline bool intersect_quadric_on_span(const LeafCell& cell, double ox,
                                                             double oy, double oz, double dx,
                                                             double dy, double dz, double t0,
                                                             double t1, QuadricHit& hit) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  // Re-center at the span's middle (finite: a moving ray leaves the box).
  const double tm = 0.5 * t0 + 0.5 * t1;
  const double mx = ox + tm * dx, my = oy + tm * dy, mz = oz + tm * dz;
  const double s = cell.frame.inv_scale;
  const double lx = (mx - cell.frame.center[0]) * s;
  const double ly = (my - cell.frame.center[1]) * s;
  const double lz = (mz - cell.frame.center[2]) * s;
  const double ux = dx * s, uy = dy * s, uz = dz * s;

  const auto& c = cell.quadric.c;
  // Half the gradient at the local origin: M3 o + m.
  const double hx = c[0] * lx + c[1] * ly + c[2] * lz + c[3];
  const double hy = c[1] * lx + c[4] * ly + c[5] * lz + c[6];
  const double hz = c[2] * lx + c[5] * ly + c[7] * lz + c[8];
  const double A = ux * (c[0] * ux + 2 * (c[1] * uy + c[2] * uz)) +
                   uy * (c[4] * uy + 2 * (c[5] * uz)) + uz * (c[7] * uz);
  const double B = 2 * (ux * hx + uy * hy + uz * hz);
  // o^T M3 o + 2 m.o + j = o.(M3 o + m) + m.o + j
  const double C = (lx * hx + ly * hy + lz * hz) + (c[3] * lx + c[6] * ly + c[8] * lz + c[9]);

  const double D = B * B - 4 * A * C;
  if (!(D >= 0.0)) return false;
  const double root_d = std::sqrt(D);
  const double q = -0.5 * (B + (B >= 0 ? root_d : -root_d));
  const double r_a = A != 0.0 ? q / A : inf;
  const double r_b = q != 0.0 ? C / q : inf;
  const double dt_near = std::min(r_a, r_b);
  const double dt_far = std::max(r_a, r_b);
  const double t_near = tm + dt_near;
  const double t_far = tm + dt_far;
  const bool near_ok = (t_near >= t0) & (t_near <= t1);
  const bool far_ok = (t_far >= t0) & (t_far <= t1);
  if (!(near_ok | far_ok)) return false;
  const double dt = near_ok ? dt_near : dt_far;

  // Gradient at the hit: 2 (M3 p + m) in local coordinates, times inv_scale in model ones.
  const double px = lx + dt * ux, py = ly + dt * uy, pz = lz + dt * uz;
  const double gx = 2 * s * (c[0] * px + c[1] * py + c[2] * pz + c[3]);
  const double gy = 2 * s * (c[1] * px + c[4] * py + c[5] * pz + c[6]);
  const double gz = 2 * s * (c[2] * px + c[5] * py + c[7] * pz + c[8]);

  const Box3& box = cell.box;
  const double b0 = detail::unit_coordinate(mx + dt * dx, box.lo[0], box.extent(0));
  const double b1 = detail::unit_coordinate(my + dt * dy, box.lo[1], box.extent(1));
  const double b2 = detail::unit_coordinate(mz + dt * dz, box.lo[2], box.extent(2));
  const double ax = std::abs(gx), ay = std::abs(gy), az = std::abs(gz);
  const bool x_dominant = (ax >= ay) & (ax >= az);
  const bool y_dominant = !x_dominant & (ay >= az);

  hit.t = tm + dt;
  hit.gradient = {gx, gy, gz};
  hit.u = x_dominant ? b1 : (y_dominant ? b2 : b0);
  hit.v = x_dominant ? b2 : (y_dominant ? b0 : b1);
  return true;
}

// Scalar core, one ray given as six doubles (model normalized coordinates; the direction need
// not be unit length). Returns whether the ray hits the cell's quadric at some t in
// [tnear, tfar] whose point lies in the cell's box (within box_face_tolerance); `hit` is
// written only on a hit.
//
// Method: clip [tnear, tfar] to the padded box (slab test; a miss exits before any quadric
// work), re-center the ray at the middle of that span and map it into the cell's LocalFrame
// (origin (o - center) * inv_scale, direction d * inv_scale, so t is unchanged). The local
// origin is then O(1) however far the camera is, so A t^2 + B t + C (A = d^T M d,
// B = 2 d^T M o, C = o^T M o in homogeneous form) is well conditioned. Roots by the stable
// formula q = -(B + sign(B) sqrt(D)) / 2, t = C/q and q/A: C/q is the root that stays accurate
// as A -> 0 and tends to the linear root -C/B, while q/A runs off to infinity (and is discarded
// by the span test), so the linear case needs no threshold on A: only an exact A == 0 (or
// q == 0) is excluded to avoid dividing by zero. D < 0 is a miss. The nearer root inside the
// span wins, else the farther one. The arithmetic is one fixed sequence per ray (the early
// exits only skip work whose result would be discarded), so every caller, whatever its packet
// width, gets bit-identical hits.
[[gnu::always_inline]] inline bool intersect_clipped_lane(const PaddedBox& box,
                                                          const LeafCell& cell, double ox,
                                                          double oy, double oz, double dx,
                                                          double dy, double dz, double tnear,
                                                          double tfar, QuadricHit& hit) {
  double t0, t1;
  if (!clip_to_padded_box(box, ox, oy, oz, dx, dy, dz, tnear, tfar, t0, t1)) return false;
  return intersect_quadric_on_span(cell, ox, oy, oz, dx, dy, dz, t0, t1, hit);
}

[[gnu::always_inline]] inline bool intersect_clipped_lane(const LeafCell& cell, double ox,
                                                          double oy, double oz, double dx,
                                                          double dy, double dz, double tnear,
                                                          double tfar, QuadricHit& hit) {
  return intersect_clipped_lane(padded_box(cell.box), cell, ox, oy, oz, dx, dy, dz, tnear, tfar,
                                hit);
}

// Nearest intersection of the ray (model normalized coordinates) with the cell's clipped
// quadric with t in [tnear, tfar]; see intersect_clipped_lane.
inline std::optional<QuadricHit> intersect_clipped(const LeafCell& cell, const Ray& ray,
                                                   double tnear, double tfar) {
  QuadricHit hit;
  const bool found =
      intersect_clipped_lane(cell, ray.origin[0], ray.origin[1], ray.origin[2], ray.direction[0],
                             ray.direction[1], ray.direction[2], tnear, tfar, hit);
  if (!found) return std::nullopt;
  return hit;
}

}  // namespace quadrics
