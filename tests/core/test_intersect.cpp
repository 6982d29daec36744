// Kernel vs brute force: intersect_ray() against dense sampling of the sign of F along the
// ray clipped to the box, plus bisection, evaluated in long double in the cell's frame without
// the kernel's re-centering or quadratic formula.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <random>
#include <string>

#include "quadric_core/intersect.hpp"
#include "quadric_core/intersect_packet.hpp"

namespace quadrics {
namespace {

using Mat3 = Eigen::Matrix3d;
using LD = long double;
constexpr double kInf = std::numeric_limits<double>::infinity();

// F(x) = (x - a)^T H (x - a) + g.(x - a) + k, expanded into the 10 coefficients.
core::Quadric expand(const Mat3& H, const Vec3& g, double k, const Vec3& a) {
  const Vec3 b = -H * a + 0.5 * g;
  const double j = a.dot(H * a) - g.dot(a) + k;
  return core::Quadric{{H(0, 0), H(0, 1), H(0, 2), b[0], H(1, 1), H(1, 2), b[1], H(2, 2), b[2], j}};
}

LD eval_ld(const core::Quadric& q, LD x, LD y, LD z) {
  const auto& c = q.c;
  return x * (c[0] * x + 2 * (c[1] * y + c[2] * z + c[3])) +
         y * (c[4] * y + 2 * (c[5] * z + c[6])) + z * (c[7] * z + 2 * c[8]) + c[9];
}

// Sum of the absolute values of F's terms: the scale against which |F| ~ 0 is judged.
LD eval_abs(const core::Quadric& q, LD x, LD y, LD z) {
  const auto& c = q.c;
  x = std::fabs(x), y = std::fabs(y), z = std::fabs(z);
  return std::fabs(c[0]) * x * x + 2 * std::fabs(c[1]) * x * y + 2 * std::fabs(c[2]) * x * z +
         2 * std::fabs(c[3]) * x + std::fabs(c[4]) * y * y + 2 * std::fabs(c[5]) * y * z +
         2 * std::fabs(c[6]) * y + std::fabs(c[7]) * z * z + 2 * std::fabs(c[8]) * z +
         std::fabs(c[9]);
}

struct Brute {
  bool hit = false;
  double t = 0;
  bool tangent = false;  // F nearly touches zero without a resolvable sign change
};

class BruteForce {
 public:
  BruteForce(const core::ClippedQuadric& cell, const Ray& ray) : cell_(cell), ray_(ray) {}

  // First root of F in [tnear, tfar] with the point inside the box grown by `grow` (model
  // units, negative shrinks); the t interval is grown by `tgrow`.
  // `keep_axis` (if >= 0) is an axis whose faces are not grown.
  Brute run(double tnear, double tfar, double grow, double tgrow, int keep_axis = -1) const {
    LD t0 = LD(tnear) - tgrow, t1 = LD(tfar) + tgrow;
    for (int i = 0; i < 3; ++i) {
      const LD g = i == keep_axis ? 0 : grow;
      const LD lo = LD(cell_.box.lo[i]) - g, hi = LD(cell_.box.hi[i]) + g;
      const LD o = ray_.origin[i], d = ray_.direction[i];
      if (d == 0) {
        if (o < lo || o > hi) return {};
        continue;
      }
      LD ta = (lo - o) / d, tb = (hi - o) / d;
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
    }
    if (!(t0 <= t1)) return {};
    return first_root(t0, t1);
  }

 private:
  LD f(LD t) const {
    LD p[3];
    for (int i = 0; i < 3; ++i)
      p[i] = ((LD(ray_.origin[i]) - cell_.frame.center[i]) + t * LD(ray_.direction[i])) *
             LD(cell_.frame.inv_scale);
    return eval_ld(cell_.quadric, p[0], p[1], p[2]);
  }
  LD scale(LD t) const {
    LD p[3];
    for (int i = 0; i < 3; ++i)
      p[i] = ((LD(ray_.origin[i]) - cell_.frame.center[i]) + t * LD(ray_.direction[i])) *
             LD(cell_.frame.inv_scale);
    return eval_abs(cell_.quadric, p[0], p[1], p[2]);
  }
  static int sign(LD v) { return (v > 0) - (v < 0); }

  LD bisect(LD a, LD b) const {
    LD fa = f(a);
    for (int it = 0; it < 200; ++it) {
      const LD m = 0.5L * (a + b);
      if (m <= a || m >= b) break;
      const LD fm = f(m);
      if (fm == 0) return m;
      if (sign(fm) == sign(fa))
        a = m, fa = fm;
      else
        b = m;
    }
    return 0.5L * (a + b);
  }

  // Minimum of sign * F on [a, b] (F along a line is a quadratic in t: unimodal).
  LD ternary_min(LD a, LD b, int s) const {
    for (int it = 0; it < 200 && b - a > 0; ++it) {
      const LD m1 = a + (b - a) / 3, m2 = b - (b - a) / 3;
      if (s * f(m1) < s * f(m2))
        b = m2;
      else
        a = m1;
    }
    return 0.5L * (a + b);
  }

  // F along a line is a polynomial of degree <= 2, so with no sign change between samples
  // there is at most one hidden pair of roots, around the extremum of F.
  Brute hidden_roots(LD t0, LD t1) const {
    Brute out;
    const int s = sign(f(t0));
    const LD m = ternary_min(t0, t1, s);
    const LD fm = f(m);
    if (std::fabs(fm) <= 1e-10L * scale(m)) {
      out.tangent = true;
    } else if (sign(fm) != s) {
      out.hit = true;
      out.t = double(bisect(t0, m));
    }
    return out;
  }

  Brute first_root(LD t0, LD t1) const {
    constexpr int kSamples = 2048;
    LD prev_t = t0, prev_f = f(t0);
    if (prev_f == 0) return {true, double(t0), false};
    for (int k = 1; k <= kSamples; ++k) {
      const LD t = k == kSamples ? t1 : t0 + (t1 - t0) * k / kSamples;
      const LD ft = f(t);
      if (ft == 0) return {true, double(t), false};
      if (sign(ft) != sign(prev_f)) return {true, double(bisect(prev_t, t)), false};
      prev_t = t, prev_f = ft;
    }
    return hidden_roots(t0, t1);
  }

  const core::ClippedQuadric& cell_;
  const Ray& ray_;
};

// ---------------------------------------------------------------------------------------------
// Random cases.

enum class Shape {
  General,
  Plane,
  ParallelPlanes,
  Cone,
  Cylinder,
  Ellipsoid,
  Hyperboloid,
  HeightField,
  NearPlane
};
constexpr Shape kShapes[] = {Shape::General,     Shape::Plane,       Shape::ParallelPlanes,
                             Shape::Cone,        Shape::Cylinder,    Shape::Ellipsoid,
                             Shape::Hyperboloid, Shape::HeightField, Shape::NearPlane};

enum class RayKind { Toward, Inside, Grazing, AlongFace, Clipped };

struct Case {
  core::ClippedQuadric cell;
  Ray ray;
  double tnear = 0, tfar = kInf;
  Vec3 anchor;         // a point of the surface inside the box (model coordinates)
  int face_axis = -1;  // rays along a face: the ray lies exactly in a face normal to this axis
};

class CaseGenerator {
 public:
  explicit CaseGenerator(std::uint64_t seed) : rng_(seed) {}

  double uniform(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng_); }
  double log_uniform(double a, double b) { return std::exp(uniform(std::log(a), std::log(b))); }
  int pick(int n) { return std::uniform_int_distribution<int>(0, n - 1)(rng_); }
  Vec3 unit() {
    std::normal_distribution<double> n;
    Vec3 v(n(rng_), n(rng_), n(rng_));
    return v.normalized();
  }
  Mat3 rotation() { return Eigen::Quaterniond::UnitRandom().toRotationMatrix(); }

  // A cell of size `size` centered within `reach` of the origin.
  core::ClippedQuadric cell(double size, double reach) {
    core::ClippedQuadric c;
    Vec3 center(uniform(-reach, reach), uniform(-reach, reach), uniform(-reach, reach));
    for (int i = 0; i < 3; ++i) {
      const double e = size * uniform(0.3, 1.0);
      c.box.lo[i] = center[i] - 0.5 * e;
      c.box.hi[i] = center[i] + 0.5 * e;
    }
    for (int i = 0; i < 3; ++i)
      c.frame.center[i] = c.box.center(i) + 0.2 * c.box.extent(i) * uniform(-1, 1);
    c.frame.inv_scale = uniform(0.7, 1.4) / (0.75 * c.box.diagonal());
    c.kind = core::CellKind::General;
    return c;
  }

  Vec3 point_in_box(const Box3& b, double margin = 0) {
    Vec3 p;
    for (int i = 0; i < 3; ++i) p[i] = b.lo[i] + b.extent(i) * uniform(-margin, 1 + margin);
    return p;
  }

  // A quadric of the given shape (in the cell's local frame) through the local point a.
  core::Quadric quadric(Shape shape, const Vec3& a) {
    const Mat3 R = rotation();
    Mat3 H = Mat3::Zero();
    Vec3 g = Vec3::Zero();
    double k = 0;
    auto diag = [&](double x, double y, double z) {
      return Mat3(R * Vec3(x, y, z).asDiagonal() * R.transpose());
    };
    switch (shape) {
      case Shape::General:
        for (int i = 0; i < 3; ++i)
          for (int j = i; j < 3; ++j) H(i, j) = H(j, i) = uniform(-1, 1);
        g = Vec3(uniform(-1, 1), uniform(-1, 1), uniform(-1, 1));
        break;
      case Shape::Plane:
        g = unit();
        break;
      case Shape::NearPlane:  // a plane with a tiny quadratic part: A ~ 0 for most rays
        g = unit();
        H = diag(uniform(-1, 1), uniform(-1, 1), uniform(-1, 1)) * log_uniform(1e-14, 1e-6);
        break;
      case Shape::ParallelPlanes: {
        // (n.(x-a)) (n.(x-a) - gap)
        const Vec3 n = unit();
        const double gap = uniform(0.05, 0.6) * (pick(2) ? 1 : -1);
        H = n * n.transpose();
        g = -gap * n;
        break;
      }
      case Shape::Cone: {
        // Half the cones have their apex at a (rays through a hit the apex), half pass through
        // a with the apex at a - off, off along the cone: off^T C off = 0.
        const double m = log_uniform(0.2, 5);
        H = diag(1, 1, -m);
        if (pick(2)) {
          const double phi = uniform(0, 6.283185307179586), z = uniform(-0.5, 0.5);
          const Vec3 off =
              R * Vec3(std::cos(phi) * std::sqrt(m) * z, std::sin(phi) * std::sqrt(m) * z, z);
          g = 2 * H * off;
        }
        break;
      }
      case Shape::Cylinder: {
        const double r = uniform(0.05, 1.0);
        const Mat3 C = diag(1, 1, 0);
        // axis through a + r * (unit radial direction)
        const Vec3 radial = R.col(0);
        H = C, g = 2 * r * C * radial, k = 0;  // (x-a+r e)^T C (x-a+r e) - r^2
        break;
      }
      case Shape::Ellipsoid: {
        const Vec3 ax(log_uniform(0.05, 2), log_uniform(0.05, 2), log_uniform(0.05, 2));
        const Mat3 C = diag(1 / (ax[0] * ax[0]), 1 / (ax[1] * ax[1]), 1 / (ax[2] * ax[2]));
        const Vec3 dir = unit();
        const Vec3 off = dir / std::sqrt(dir.dot(C * dir));  // a - center, on the surface
        H = C, g = 2 * C * off, k = 0;                       // (x-a+off)^T C (x-a+off) - 1
        break;
      }
      case Shape::Hyperboloid: {
        const Mat3 C = diag(1, uniform(0.3, 3), -uniform(0.3, 3)) * (pick(2) ? 1 : -1);
        Vec3 off = unit();
        const double v = off.dot(C * off);
        if (std::abs(v) < 1e-3) off = R.col(0);
        H = C, g = 2 * C * off;  // (x-a+off)^T C (x-a+off) - off^T C off: through a
        break;
      }
      case Shape::HeightField: {
        // w = au^2 + buv + cv^2 + du + ev in the rotated frame (u, v, w) at a: F = h(u,v) - w.
        const Vec3 U = R.col(0), V = R.col(1), W = R.col(2);
        const double qa = uniform(-2, 2), qb = uniform(-2, 2), qc = uniform(-2, 2);
        H = qa * U * U.transpose() + 0.5 * qb * (U * V.transpose() + V * U.transpose()) +
            qc * V * V.transpose();
        g = uniform(-1, 1) * U + uniform(-1, 1) * V - W;
        break;
      }
    }
    const double f_scale = std::pow(10.0, uniform(-3, 3));
    return expand(H * f_scale, g * f_scale, k * f_scale, a);
  }

  Case make(Shape shape, RayKind kind, double size, double reach) {
    Case cs;
    cs.cell = cell(size, reach);
    const Box3& b = cs.cell.box;
    cs.anchor = point_in_box(b);
    const Vec3 fc(cs.cell.frame.center[0], cs.cell.frame.center[1], cs.cell.frame.center[2]);
    const double s = cs.cell.frame.inv_scale;
    cs.cell.quadric = quadric(shape, (cs.anchor - fc) * s);
    aim(cs, kind, size);
    return cs;
  }

  // A new ray of the given kind for the case's cell and anchor (tnear, tfar reset).
  void aim(Case& cs, RayKind kind, double size) {
    const Box3& b = cs.cell.box;
    const Vec3 fc(cs.cell.frame.center[0], cs.cell.frame.center[1], cs.cell.frame.center[2]);
    const double s = cs.cell.frame.inv_scale;
    cs.tnear = 0, cs.tfar = kInf, cs.face_axis = -1;
    const double diag = b.diagonal();
    const double speed = std::pow(10.0, uniform(-2, 2));  // |d|
    Vec3 dir = unit();
    Vec3 origin;
    switch (kind) {
      case RayKind::Toward: {
        const Vec3 target = point_in_box(b, 0.2);
        const double dist = size < 1e-3 ? uniform(0.5, 3.0) : diag * uniform(1, 6);
        origin = target - dist * dir;
        break;
      }
      case RayKind::Clipped: {
        const Vec3 target = point_in_box(b, 0.1);
        origin = target - diag * uniform(1, 3) * dir;
        break;
      }
      case RayKind::Inside:
        origin = point_in_box(b);
        break;
      case RayKind::Grazing: {
        // Tangent to the surface at the anchor, offset along the normal by a tiny amount.
        const auto gl = cs.cell.quadric.gradient(
            (cs.anchor[0] - fc[0]) * s, (cs.anchor[1] - fc[1]) * s, (cs.anchor[2] - fc[2]) * s);
        Vec3 n(gl[0], gl[1], gl[2]);
        if (n.norm() == 0) n = unit();
        n.normalize();
        dir = (dir - dir.dot(n) * n).normalized();
        const double offset = diag * log_uniform(1e-7, 1e-2) * (pick(2) ? 1 : -1);
        origin = cs.anchor + offset * n - diag * uniform(0.5, 2) * dir;
        break;
      }
      case RayKind::AlongFace: {
        const int axis = cs.face_axis = pick(3);
        origin = point_in_box(b, 0.5);
        origin[axis] = pick(2) ? b.lo[axis] : b.hi[axis];
        dir[axis] = 0;
        dir.normalize();
        origin -= diag * uniform(0, 2) * dir;
        break;
      }
    }
    for (int i = 0; i < 3; ++i) {
      cs.ray.origin[i] = origin[i];
      cs.ray.direction[i] = dir[i] * speed;
    }
    if (kind == RayKind::Clipped) {
      // tnear / tfar inside the box span, so clipping by the interval matters.
      const double span = diag * 3 / speed;
      cs.tnear = uniform(0, span);
      cs.tfar = cs.tnear + uniform(0, span);
    } else if (kind == RayKind::Inside) {
      cs.tnear = 0;
      cs.tfar = pick(4) ? kInf : uniform(0, diag / speed);
    }
  }

 private:
  std::mt19937_64 rng_;
};

struct Tally {
  int cases = 0, hits = 0, misses = 0, tangent = 0, boundary = 0, failures = 0;
  std::string first_failure;
};

bool same(const Brute& a, bool hit, double t, double tol) {
  return a.hit == hit && (!hit || std::abs(a.t - t) <= tol);
}

std::string describe(const Case& cs, bool khit, double kt, const Brute& b) {
  char buf[1024];
  const auto& c = cs.cell;
  std::snprintf(buf, sizeof buf,
                "kernel %s t=%.17g, brute %s t=%.17g\n box lo (%.17g %.17g %.17g) hi (%.17g "
                "%.17g %.17g)\n frame (%.17g %.17g %.17g) s=%.17g\n ray o (%.17g %.17g %.17g) "
                "d (%.17g %.17g %.17g) [%.17g, %.17g]\n q %.17g %.17g %.17g %.17g %.17g %.17g "
                "%.17g %.17g %.17g %.17g",
                khit ? "hit" : "miss", kt, b.hit ? "hit" : "miss", b.t, c.box.lo[0], c.box.lo[1],
                c.box.lo[2], c.box.hi[0], c.box.hi[1], c.box.hi[2], c.frame.center[0],
                c.frame.center[1], c.frame.center[2], c.frame.inv_scale, cs.ray.origin[0],
                cs.ray.origin[1], cs.ray.origin[2], cs.ray.direction[0], cs.ray.direction[1],
                cs.ray.direction[2], cs.tnear, cs.tfar, c.quadric.c[0], c.quadric.c[1],
                c.quadric.c[2], c.quadric.c[3], c.quadric.c[4], c.quadric.c[5], c.quadric.c[6],
                c.quadric.c[7], c.quadric.c[8], c.quadric.c[9]);
  return buf;
}

// Compares one case; ambiguous cases (a root within the face tolerance of the box or the
// t interval, or a tangent touch) must match one of the two bracketing answers.
void check(const Case& cs, Tally& tally) {
  ++tally.cases;
  const BruteForce brute(cs.cell, cs.ray);
  const double speed = Vec3(cs.ray.direction[0], cs.ray.direction[1], cs.ray.direction[2]).norm();
  const double L = cs.cell.box.diagonal() / speed;  // t-length of the cell
  const double tol = 1e-6 * L;
  const double pad = 2 * core::box_face_tolerance(cs.cell.box);
  const double dt = 1e-9 * L;

  const auto k = core::intersect_ray(cs.cell, cs.ray, cs.tnear, cs.tfar);
  const bool khit = k.has_value();
  const double kt = khit ? k->t : 0;
  const Brute exact = brute.run(cs.tnear, cs.tfar, 0, 0);
  // A ray lying in a face is inside the closed box on that axis; the other faces may be
  // ambiguous.
  const Brute inner = brute.run(cs.tnear, cs.tfar, -pad, -dt, cs.face_axis);
  const Brute outer = brute.run(cs.tnear, cs.tfar, pad, dt, cs.face_axis);
  auto fail = [&](const std::string& why) {
    if (tally.failures++ == 0) tally.first_failure = why + ": " + describe(cs, khit, kt, exact);
  };
  if (exact.tangent || inner.tangent || outer.tangent) {
    ++tally.tangent;
  } else if (inner.hit == outer.hit && (!inner.hit || std::abs(inner.t - outer.t) <= tol)) {
    if (!same(exact, khit, kt, tol)) fail("mismatch");
  } else {
    ++tally.boundary;
    if (!same(inner, khit, kt, tol) && !same(outer, khit, kt, tol)) fail("boundary mismatch");
  }
  if (khit) {
    ++tally.hits;
    // The hit point is in the padded box and [tnear, tfar]; the gradient is F's, in the model
    // frame; u, v in [0, 1].
    if (kt < cs.tnear || kt > cs.tfar) fail("t outside [tnear, tfar]");
    const auto& f = cs.cell.frame;
    Vec3 p, local;
    for (int i = 0; i < 3; ++i) {
      p[i] = cs.ray.origin[i] + kt * cs.ray.direction[i];
      local[i] = double(((LD(cs.ray.origin[i]) - f.center[i]) + LD(kt) * cs.ray.direction[i]) *
                        LD(f.inv_scale));
      if (p[i] < cs.cell.box.lo[i] - 2 * pad - 1e-9 * L * std::abs(cs.ray.direction[i]) ||
          p[i] > cs.cell.box.hi[i] + 2 * pad + 1e-9 * L * std::abs(cs.ray.direction[i]))
        fail("hit outside the box");
    }
    const auto g = cs.cell.quadric.gradient(local[0], local[1], local[2]);
    const Vec3 expect = Vec3(g[0], g[1], g[2]) * f.inv_scale;
    const Vec3 got(k->gradient[0], k->gradient[1], k->gradient[2]);
    // Relative to the gradient's scale in the cell (near a cone apex it vanishes).
    const auto& q = cs.cell.quadric.c;
    const double coef =
        std::max({std::abs(q[0]), std::abs(q[1]), std::abs(q[2]), std::abs(q[3]), std::abs(q[4]),
                  std::abs(q[5]), std::abs(q[6]), std::abs(q[7]), std::abs(q[8])});
    if ((got - expect).norm() > 1e-6 * expect.norm() + 1e-9 * coef * f.inv_scale) {
      char buf[256];
      std::snprintf(buf, sizeof buf, "gradient (%g %g %g) expected (%g %g %g)", got[0], got[1],
                    got[2], expect[0], expect[1], expect[2]);
      fail(buf);
    }
    if (!(k->u >= 0 && k->u <= 1 && k->v >= 0 && k->v <= 1)) fail("u, v outside [0, 1]");
    // u, v: box coordinates of the two axes after the gradient's dominant one, cyclically.
    const Vec3 ga = expect.cwiseAbs();
    int axis = 0;
    ga.maxCoeff(&axis);
    Vec3 sorted = ga;
    std::sort(sorted.data(), sorted.data() + 3);
    if (sorted[2] - sorted[1] > 1e-6 * sorted[2]) {
      const auto& bx = cs.cell.box;
      const int i = (axis + 1) % 3, j = (axis + 2) % 3;
      const double eu = std::clamp((p[i] - bx.lo[i]) / bx.extent(i), 0.0, 1.0);
      const double ev = std::clamp((p[j] - bx.lo[j]) / bx.extent(j), 0.0, 1.0);
      if (std::abs(eu - k->u) > 1e-6 || std::abs(ev - k->v) > 1e-6) fail("u, v");
    }
  } else {
    ++tally.misses;
  }
}

Tally run_batch(std::uint64_t seed, RayKind kind, int per_shape, double size_lo, double size_hi,
                double reach) {
  CaseGenerator gen(seed);
  Tally tally;
  for (Shape shape : kShapes)
    for (int i = 0; i < per_shape; ++i)
      check(gen.make(shape, kind, gen.log_uniform(size_lo, size_hi), reach), tally);
  return tally;
}

void expect_clean(const Tally& t, const char* what) {
  SCOPED_TRACE(what);
  EXPECT_EQ(t.failures, 0) << t.first_failure;
  // The batches are meant to exercise both outcomes and rarely be ambiguous.
  EXPECT_GT(t.hits, t.cases / 10);
  EXPECT_GT(t.misses, 0);
  EXPECT_LT(t.tangent + t.boundary, t.cases / 20 + 5);
  std::printf("%s: %d cases, %d hits, %d misses, %d tangent, %d boundary\n", what, t.cases, t.hits,
              t.misses, t.tangent, t.boundary);
}

TEST(KernelVsBruteForce, RaysTowardCells) {
  expect_clean(run_batch(1, RayKind::Toward, 300, 1e-3, 1.0, 1.0), "toward");
}
TEST(KernelVsBruteForce, RaysStartingInside) {
  expect_clean(run_batch(2, RayKind::Inside, 200, 1e-3, 1.0, 1.0), "inside");
}
TEST(KernelVsBruteForce, GrazingRays) {
  const Tally t = run_batch(3, RayKind::Grazing, 200, 1e-3, 1.0, 1.0);
  EXPECT_EQ(t.failures, 0) << t.first_failure;
  EXPECT_GT(t.hits, t.cases / 5);
  EXPECT_LT(t.tangent + t.boundary, t.cases / 10);
  std::printf("grazing: %d cases, %d hits, %d tangent, %d boundary\n", t.cases, t.hits, t.tangent,
              t.boundary);
}
TEST(KernelVsBruteForce, RaysAlongBoxFaces) {
  expect_clean(run_batch(4, RayKind::AlongFace, 200, 1e-3, 1.0, 1.0), "along faces");
}
TEST(KernelVsBruteForce, TnearTfarClipping) {
  expect_clean(run_batch(5, RayKind::Clipped, 200, 1e-3, 1.0, 1.0), "clipped");
}
TEST(KernelVsBruteForce, TinyCellsFarFromOrigin) {
  expect_clean(run_batch(6, RayKind::Toward, 200, 1e-7, 1e-5, 1.0), "tiny toward");
  expect_clean(run_batch(7, RayKind::Inside, 100, 1e-7, 1e-5, 1.0), "tiny inside");
  const Tally g = run_batch(8, RayKind::Grazing, 100, 1e-7, 1e-5, 1.0);
  EXPECT_EQ(g.failures, 0) << g.first_failure;
}

// ---------------------------------------------------------------------------------------------
// Exact answers.

core::ClippedQuadric unit_cell(const core::Quadric& q) {
  core::ClippedQuadric c;
  c.box.lo = {-1, -1, -1};
  c.box.hi = {1, 1, 1};
  c.quadric = q;
  c.kind = core::CellKind::General;
  return c;
}

TEST(Kernel, SphereNearRootAndGradient) {
  // x^2 + y^2 + z^2 - 0.25, in a frame centered at 0.5 with scale 2 in a box [0,1]^3.
  core::ClippedQuadric c;
  c.box.lo = {0, 0, 0};
  c.box.hi = {1, 1, 1};
  c.frame.center = {0.5, 0.5, 0.5};
  c.frame.inv_scale = 2;  // local radius 0.5 -> model radius 0.25
  c.quadric.c = {1, 0, 0, 0, 1, 0, 0, 1, 0, -0.25};
  const auto h = core::intersect_ray(c, Ray{{0.5, 0.5, -2}, {0, 0, 2}}, 0, kInf);
  ASSERT_TRUE(h);
  EXPECT_DOUBLE_EQ(h->t, (2.25) / 2);  // z = 0.25
  EXPECT_NEAR(h->gradient[0], 0, 1e-15);
  EXPECT_NEAR(h->gradient[1], 0, 1e-15);
  EXPECT_DOUBLE_EQ(h->gradient[2], 2 * 2 * (-0.5));  // outward (-z), times inv_scale
  EXPECT_DOUBLE_EQ(h->u, 0.5);
  EXPECT_DOUBLE_EQ(h->v, 0.5);
  // From inside: the far root.
  const auto in = intersect_ray(c, Ray{{0.5, 0.5, 0.5}, {0, 0, 1}}, 0, kInf);
  ASSERT_TRUE(in);
  EXPECT_DOUBLE_EQ(in->t, 0.25);
  // tfar before the surface: miss; tnear past both roots: miss.
  EXPECT_FALSE(intersect_ray(c, Ray{{0.5, 0.5, -2}, {0, 0, 1}}, 0, 2.2));
  EXPECT_FALSE(intersect_ray(c, Ray{{0.5, 0.5, -2}, {0, 0, 1}}, 2.8, kInf));
  // tnear between the roots: the far root.
  const auto mid = intersect_ray(c, Ray{{0.5, 0.5, -2}, {0, 0, 1}}, 2.5, kInf);
  ASSERT_TRUE(mid);
  EXPECT_DOUBLE_EQ(mid->t, 2.75);
  // D < 0.
  EXPECT_FALSE(intersect_ray(c, Ray{{0.9, 0.5, -2}, {0, 0, 1}}, 0, kInf));
}

TEST(ClippedQuadric, EvalGradientAndTaubinDistanceInModelCoordinates) {
  // The sphere above: F = (2 (p - 0.5))^2 - 0.25 with p in model coordinates.
  core::ClippedQuadric c;
  c.box = Box3{{0, 0, 0}, {1, 1, 1}};
  c.frame.center = {0.5, 0.5, 0.5};
  c.frame.inv_scale = 2;
  c.quadric.c = {1, 0, 0, 0, 1, 0, 0, 1, 0, -0.25};
  c.kind = core::CellKind::General;
  const Vec3 p{0.5, 0.5, 1};  // local (0, 0, 1)
  EXPECT_EQ(c.eval(p), 0.75);
  EXPECT_EQ(c.gradient(p), Vec3(0, 0, 4));  // local gradient (0, 0, 2) times inv_scale
  EXPECT_EQ(c.taubin_distance(p), 0.75 / 4);
  EXPECT_EQ(c.eval(Vec3{0.5, 0.75, 0.5}), 0);  // on the sphere
  EXPECT_EQ(c.taubin_distance(Vec3{0.5, 0.75, 0.5}), 0);
  EXPECT_EQ(c.taubin_distance(Vec3{0.5, 0.5, 0.5}), 1e30);  // grad F = 0, F != 0
  // The kernel's gradient is this gradient at the hit.
  const auto h = core::intersect_ray(c, Ray{{0.5, 0.5, -2}, {0, 0, 2}}, 0, kInf);
  ASSERT_TRUE(h);
  EXPECT_LT((h->gradient - c.gradient(Vec3{0.5, 0.5, 0.25})).norm(), 1e-14);
  // Bitwise equality of every field.
  core::ClippedQuadric d = c;
  EXPECT_TRUE(d.same_bits(c));
  d.quadric.c[9] = std::nextafter(-0.25, 0.0);
  EXPECT_FALSE(d.same_bits(c));
  d = c;
  d.box.hi[1] = 0.75;
  EXPECT_FALSE(d.same_bits(c));
  d = c;
  d.kind = core::CellKind::Bivariate;
  EXPECT_FALSE(d.same_bits(c));
  d = c;
  d.quadric.c[1] = -0.0;  // equal as a number, not as bits
  EXPECT_EQ(c.quadric.c[1], 0.0);
  EXPECT_FALSE(d.same_bits(c));
}

TEST(Kernel, NearRootOutsideBoxTakesFarRoot) {
  // Sphere of radius 0.5 at the origin, box only the upper half z in [0, 1]: a ray up the
  // z axis enters the sphere at z = -0.5 (outside the box) and leaves at z = 0.5 (inside).
  core::ClippedQuadric c = unit_cell(core::Quadric{{1, 0, 0, 0, 1, 0, 0, 1, 0, -0.25}});
  c.box.lo[2] = 0;
  const auto h = core::intersect_ray(c, Ray{{0, 0, -3}, {0, 0, 1}}, 0, kInf);
  ASSERT_TRUE(h);
  EXPECT_DOUBLE_EQ(h->t, 3.5);
  EXPECT_GT(h->gradient[2], 0);
  // Both roots outside the box: miss.
  c.box.lo[2] = -0.4;
  c.box.hi[2] = 0.4;
  EXPECT_FALSE(intersect_ray(c, Ray{{0, 0, -3}, {0, 0, 1}}, 0, kInf));
}

TEST(Kernel, LinearCaseAndDegenerateRays) {
  // Plane z = 0.25 (F = 2 * 0.5 z - 0.25): A == 0 exactly.
  const core::ClippedQuadric plane = unit_cell(core::Quadric{{0, 0, 0, 0, 0, 0, 0, 0, 0.5, -0.25}});
  const auto h = core::intersect_ray(plane, Ray{{0.1, 0.2, -1}, {0, 0, 4}}, 0, kInf);
  ASSERT_TRUE(h);
  EXPECT_DOUBLE_EQ(h->t, 1.25 / 4);
  EXPECT_DOUBLE_EQ(h->gradient[2], 1.0);
  // Ray parallel to the plane (A = B = 0): miss, also when lying in it (F == 0 along the ray).
  EXPECT_FALSE(intersect_ray(plane, Ray{{-2, 0, 0}, {1, 0, 0}}, 0, kInf));
  EXPECT_FALSE(intersect_ray(plane, Ray{{-2, 0, 0.25}, {1, 0, 0}}, 0, kInf));
  // Zero direction: miss, no NaN trouble.
  EXPECT_FALSE(intersect_ray(plane, Ray{{0, 0, 0.25}, {0, 0, 0}}, 0, kInf));
  // Cylinder x^2 + y^2 = 0.25 along z, ray along its axis: A = 0, B = 0, C < 0: miss.
  const core::ClippedQuadric cyl = unit_cell(core::Quadric{{1, 0, 0, 0, 1, 0, 0, 0, 0, -0.25}});
  EXPECT_FALSE(intersect_ray(cyl, Ray{{0, 0, -3}, {0, 0, 1}}, 0, kInf));
  // A cone x^2 + y^2 - z^2 through its apex: a double root at the apex.
  const core::ClippedQuadric cone = unit_cell(core::Quadric{{1, 0, 0, 0, 1, 0, 0, -1, 0, 0}});
  const auto apex = intersect_ray(cone, Ray{{-2, 0, 0}, {1, 0, 0}}, 0, kInf);
  ASSERT_TRUE(apex);
  EXPECT_DOUBLE_EQ(apex->t, 2.0);
}

TEST(Kernel, NearlyPlanarIsAccurate) {
  // F = eps x^2 + z, a ray along x at height z0: roots of eps t^2 ... the physically relevant
  // root is where z + eps x^2 = 0. With eps = 1e-12 the naive formula loses ~12 digits.
  const double eps = 1e-12;
  const core::ClippedQuadric c = unit_cell(core::Quadric{{eps, 0, 0, 0, 0, 0, 0, 0, 0.5, 0}});
  // Ray from (-0.5, 0, 1) downward-slanted: o + t d, d = (1, 0, -1).
  const auto h = core::intersect_ray(c, Ray{{-0.5, 0, 1}, {1, 0, -1}}, 0, kInf);
  ASSERT_TRUE(h);
  // eps (t - 0.5)^2 + 1 - t = 0 -> t = 1 + eps (t-0.5)^2 ~ 1 + eps/4.
  const double expect = 1 + eps * 0.25;
  EXPECT_NEAR(h->t, expect, 4e-16);
}

TEST(Kernel, FaceToleranceIsSmallButClosesCracks) {
  // A tilted plane crossing the face x = 0.5 shared by two cells with different frames: rays
  // aimed at points of the plane exactly on the shared face hit at least one cell.
  Box3 left{{0, 0, 0}, {0.5, 1, 1}}, right{{0.5, 0, 0}, {1, 1, 1}};
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> U(0, 1);
  int cracks = 0, hits = 0;
  for (int i = 0; i < 20000; ++i) {
    // Plane n.x = n.p through p on the face.
    const Vec3 p(0.5, U(rng), U(rng));
    Vec3 n(U(rng) - 0.5, U(rng) - 0.5, U(rng) - 0.5);
    n.normalize();
    core::ClippedQuadric a, b;
    a.box = left, b.box = right;
    a.frame.center = {0.31 + 0.1 * U(rng), 0.47, 0.52};
    a.frame.inv_scale = 1.7 + U(rng);
    b.frame.center = {0.77, 0.4 + 0.1 * U(rng), 0.58};
    b.frame.inv_scale = 1.3 + U(rng);
    for (core::ClippedQuadric* c : {&a, &b}) {
      // Model F = n.(x - p) = n.(local / s + center - p): g = n / s, k = n.(center - p).
      const Vec3 ctr(c->frame.center[0], c->frame.center[1], c->frame.center[2]);
      const double s = c->frame.inv_scale;
      c->quadric.c = {
          0, 0, 0, 0.5 * n[0] / s, 0, 0, 0.5 * n[1] / s, 0, 0.5 * n[2] / s, n.dot(ctr - p)};
    }
    const Vec3 eye(U(rng) * 3 - 1, U(rng) * 3 - 1, -2 - U(rng));
    Ray r;
    for (int k = 0; k < 3; ++k) r.origin[k] = eye[k], r.direction[k] = p[k] - eye[k];
    const bool ha = core::intersect_ray(a, r, 0, kInf).has_value();
    const bool hb = intersect_ray(b, r, 0, kInf).has_value();
    hits += ha || hb;
    cracks += !(ha || hb);
  }
  // Rays whose plane root is beyond the face in both cells only happen with no tolerance.
  EXPECT_EQ(cracks, 0);
  EXPECT_GT(hits, 19000);
  // And the tolerance is tiny: a surface point 1e-7 of the cell outside the box is rejected.
  core::ClippedQuadric c =
      unit_cell(core::Quadric{{0, 0, 0, 0, 0, 0, 0, 0, 0.5, -0.25}});  // z = 0.25
  c.box.hi[0] = 0.1;
  EXPECT_TRUE(core::intersect_ray(c, Ray{{0.1, 0, -1}, {0, 0, 1}}, 0, kInf));
  EXPECT_TRUE(core::intersect_ray(c, Ray{{0.1 + 1e-10, 0, -1}, {0, 0, 1}}, 0, kInf));
  EXPECT_FALSE(core::intersect_ray(c, Ray{{0.1 + 2e-7, 0, -1}, {0, 0, 1}}, 0, kInf));
  EXPECT_LT(core::box_face_tolerance(c.box), 1e-8);
}

// Every packet kernel this CPU runs (baseline, AVX2, AVX-512) against the scalar kernel, lane
// by lane: bit-identical hit/miss, t, gradient and u, v, on every shape and ray kind, with
// random active masks and the lanes' rays differing within a packet as they do in Embree's.
void check_packet_kernel(const core::PacketKernel& kernel, std::uint64_t seed) {
  constexpr RayKind kKinds[] = {RayKind::Toward, RayKind::Inside, RayKind::Grazing,
                                RayKind::AlongFace, RayKind::Clipped};
  CaseGenerator gen(seed);
  long hits = 0, lanes_checked = 0;
  for (int rep = 0; rep < 600; ++rep) {
    const Shape shape = kShapes[rep % 9];
    const double size = gen.log_uniform(1e-4, 1);
    const Case base = gen.make(shape, RayKind::Toward, size, 1);
    const Box3 box = core::padded_box(base.cell.box);
    core::RayPacket8 rays;
    for (int i = 0; i < 8; ++i) {
      // Rays of every kind at the packet's one cell, as Embree sends them.
      Case c = base;
      gen.aim(c, kKinds[gen.pick(5)], size);
      rays.ox[i] = c.ray.origin[0], rays.oy[i] = c.ray.origin[1], rays.oz[i] = c.ray.origin[2];
      rays.dx[i] = c.ray.direction[0], rays.dy[i] = c.ray.direction[1];
      rays.dz[i] = c.ray.direction[2];
      rays.tnear[i] = c.tnear, rays.tfar[i] = c.tfar;
    }
    const unsigned active = rep % 3 == 0 ? 0xFFu : unsigned(gen.pick(256));
    core::HitPacket8 out;
    const unsigned found = kernel.intersect(box, base.cell, rays, active, out);
    ASSERT_EQ(found & ~active, 0u) << kernel.name;
    for (int i = 0; i < 8; ++i) {
      if (!((active >> i) & 1u)) continue;
      ++lanes_checked;
      const Ray ray{{rays.ox[i], rays.oy[i], rays.oz[i]}, {rays.dx[i], rays.dy[i], rays.dz[i]}};
      const std::optional<core::QuadricHit> h =
          core::intersect_ray(box, base.cell, ray, rays.tnear[i], rays.tfar[i]);
      ASSERT_EQ(h.has_value(), bool((found >> i) & 1u))
          << kernel.name << " rep " << rep << " lane " << i;
      if (!h) continue;
      ++hits;
      EXPECT_EQ(h->t, out.t[i]) << kernel.name;
      EXPECT_EQ(h->gradient[0], out.gx[i]) << kernel.name;
      EXPECT_EQ(h->gradient[1], out.gy[i]) << kernel.name;
      EXPECT_EQ(h->gradient[2], out.gz[i]) << kernel.name;
      EXPECT_EQ(h->u, out.u[i]) << kernel.name;
      EXPECT_EQ(h->v, out.v[i]) << kernel.name;
    }
  }
  // The comparison means something only if both outcomes occur often.
  EXPECT_GT(hits, lanes_checked / 5) << kernel.name;
  EXPECT_LT(hits, lanes_checked * 4 / 5) << kernel.name;
}

TEST(PacketKernel, EveryInstructionSetMatchesSingleRaysBitwise) {
  const std::vector<core::PacketKernel> kernels = core::packet_kernels();
  ASSERT_FALSE(kernels.empty());
  EXPECT_STREQ(kernels.front().name, "baseline");
  std::uint64_t seed = 21;
  for (const core::PacketKernel& k : kernels) {
    SCOPED_TRACE(k.name);
    check_packet_kernel(k, seed++);
  }
}

TEST(PacketKernel, ChoosesTheWidestAndRefusesUnknownNames) {
  EXPECT_STREQ(core::best_packet_kernel().name, core::packet_kernels().back().name);
  EXPECT_EQ(core::packet_kernel("baseline").intersect, core::packet_kernels().front().intersect);
  EXPECT_THROW(core::packet_kernel("avx1024"), std::runtime_error);
}

}  // namespace
}  // namespace quadrics
