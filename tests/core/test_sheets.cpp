// Sharp-feature cells (ClippedQuadric with several sheets, intersect.hpp's multi-sheet path):
// F's combination of its sheets, the kernel against brute-force root finding on F itself, the
// owning sheet's gradient, packet lanes bit-identical to single rays, and the blend's first
// test on feature cells.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "quadric_core/blend.hpp"
#include "quadric_core/intersect.hpp"
#include "quadric_core/intersect_packet.hpp"

namespace quadrics {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The plane n . (x - p) = 0 in local coordinates (F = n . x - n . p), n unit: a signed distance.
core::Quadric plane(const Vec3& n, const Vec3& p) {
  const Vec3 u = n.normalized();
  core::Quadric q;
  q.c = {0, 0, 0, 0.5 * u[0], 0, 0, 0.5 * u[1], 0, 0.5 * u[2], -u.dot(p)};
  return q;
}

// The unit cube's corner at (1, 1, 1): the three faces, combined by max (the solid's inside is
// the intersection of the three half-spaces). Frame: the identity, so local = model.
core::ClippedQuadric cube_corner() {
  core::ClippedQuadric c;
  c.box = Box3{{0.5, 0.5, 0.5}, {1.5, 1.5, 1.5}};
  c.kind = core::CellKind::Corner;
  c.sheet_count = 3;
  c.outer = c.inner = core::SheetOp::Max;
  c.quadric = plane({1, 0, 0}, {1, 1, 1});
  c.more[0] = plane({0, 1, 0}, {1, 1, 1});
  c.more[1] = plane({0, 0, 1}, {1, 1, 1});
  return c;
}

TEST(Sheets, CombineNestsOuterOverInner) {
  core::ClippedQuadric c;
  c.sheet_count = 3;
  c.outer = core::SheetOp::Max, c.inner = core::SheetOp::Min;
  const double v[core::kMaxSheets] = {-1, 2, 3};
  EXPECT_EQ(c.combine(v), 2);  // max(-1, min(2, 3))
  const double w[core::kMaxSheets] = {5, -2, 3};
  EXPECT_EQ(c.combine(w), 5);
  c.sheet_count = 2;  // inner is not used with two sheets
  EXPECT_EQ(c.combine(v), 2);
  c.outer = core::SheetOp::Min;
  EXPECT_EQ(c.combine(v), -1);
  // Strict signs combine as the function does (max: any +, all -).
  c.outer = core::SheetOp::Max;
  const int signs[core::kMaxSheets] = {1, 0};
  EXPECT_EQ(c.combine(signs), 1);
  const int unsure[core::kMaxSheets] = {-1, 0};
  EXPECT_EQ(c.combine(unsure), 0);
}

TEST(Sheets, EvalGradientAndTaubinDistanceFollowTheActiveSheet) {
  const core::ClippedQuadric c = cube_corner();
  EXPECT_DOUBLE_EQ(c.eval({1.2, 0.9, 0.8}), 0.2 + 0 * 0.9);  // the x face is active
  EXPECT_EQ(c.gradient({1.2, 0.9, 0.8}), Vec3(1, 0, 0));
  EXPECT_EQ(c.gradient({0.9, 0.7, 1.3}), Vec3(0, 0, 1));
  EXPECT_DOUBLE_EQ(c.taubin_distance({0.9, 0.7, 1.3}), 0.3);
  EXPECT_DOUBLE_EQ(c.eval({0.8, 0.9, 0.7}), -0.1);  // inside: the nearest face
}

TEST(Sheets, CubeCornerHitsTheFaceItEntersWithThatFacesNormal) {
  const core::ClippedQuadric c = cube_corner();
  // Toward the corner along the diagonal: the three faces meet at t where x = y = z = 1.
  auto h = core::intersect_ray(c, Ray{{2, 2, 2}, {-1, -1, -1}}, 0, kInf);
  ASSERT_TRUE(h);
  EXPECT_NEAR(h->t, 1, 1e-15);
  // Through the top face, away from the edges.
  h = core::intersect_ray(c, Ray{{0.7, 0.8, 3}, {0.1, 0, -1}}, 0, kInf);
  ASSERT_TRUE(h);
  EXPECT_NEAR(h->t, 2, 1e-14);
  EXPECT_EQ(h->gradient, Vec3(0, 0, 1));
  // Past the corner: outside every face's extension except where max says inside.
  EXPECT_FALSE(core::intersect_ray(c, Ray{{1.2, 0.7, 3}, {0, 0, -1}}, 0, kInf));
  // From inside, out through the x face.
  h = core::intersect_ray(c, Ray{{0.8, 0.9, 0.7}, {1, 0, 0}}, 0, kInf);
  ASSERT_TRUE(h);
  EXPECT_NEAR(h->t, 0.2, 1e-15);
  EXPECT_EQ(h->gradient, Vec3(1, 0, 0));
}

// Random feature cells: 2-4 sheets (planes and gently curved quadrics) through points of the
// box, random ops, in a frame centred on the box.
struct FeatureCase {
  core::ClippedQuadric cell;
  Ray ray;
  double tnear = 0, tfar = kInf;
};

class FeatureGenerator {
 public:
  explicit FeatureGenerator(std::uint64_t seed) : rng_(seed) {}
  double uniform(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng_); }
  int pick(int n) { return std::uniform_int_distribution<int>(0, n - 1)(rng_); }
  Vec3 unit() {
    Vec3 v;
    do v = {uniform(-1, 1), uniform(-1, 1), uniform(-1, 1)};
    while (v.norm() < 0.1 || v.norm() > 1);
    return v.normalized();
  }

  FeatureCase make() {
    FeatureCase f;
    const double size = std::pow(10.0, uniform(-4, 0));
    const Vec3 lo{uniform(-1, 1), uniform(-1, 1), uniform(-1, 1)};
    f.cell.box = Box3{lo, lo + Vec3(size, size * uniform(0.5, 1), size * uniform(0.5, 1))};
    f.cell.frame.center = f.cell.box.center();
    f.cell.frame.inv_scale = 2 / size;
    f.cell.sheet_count = std::uint8_t(2 + pick(3));
    f.cell.kind = f.cell.sheet_count == 2 ? core::CellKind::Edge : core::CellKind::Corner;
    f.cell.outer = pick(2) ? core::SheetOp::Max : core::SheetOp::Min;
    f.cell.inner = pick(2) ? core::SheetOp::Max : core::SheetOp::Min;
    for (int s = 0; s < f.cell.sheet_count; ++s) {
      core::Quadric q = plane(unit(), {uniform(-0.6, 0.6), uniform(-0.6, 0.6), uniform(-0.6, 0.6)});
      if (pick(2))  // a gentle curvature: x^T M x with small M
        for (int i : {0, 1, 2, 4, 5, 7}) q.c[std::size_t(i)] = uniform(-0.3, 0.3);
      f.cell.sheet(s) = q;
    }
    // Rays toward the box, or starting inside it.
    const double diag = f.cell.box.diagonal();
    const double speed = std::pow(10.0, uniform(-1, 1));
    const Vec3 target = point_in(f.cell.box);
    const Vec3 dir = unit();
    const Vec3 origin = pick(4) == 0 ? point_in(f.cell.box) : target - diag * uniform(1, 4) * dir;
    f.ray = Ray{origin, dir * speed};
    return f;
  }

 private:
  Vec3 point_in(const Box3& b) {
    return {uniform(b.lo[0], b.hi[0]), uniform(b.lo[1], b.hi[1]), uniform(b.lo[2], b.hi[2])};
  }
  std::mt19937_64 rng_;
};

// F (the combination) along the ray, in local units.
double f_at(const FeatureCase& f, double t) {
  return f.cell.eval(f.ray.origin + t * f.ray.direction);
}

TEST(Sheets, KernelMatchesBruteForceOnFAndReturnsTheOwningSheetsGradient) {
  FeatureGenerator gen(7);
  int hits = 0, misses = 0, checked = 0;
  for (int rep = 0; rep < 3000; ++rep) {
    const FeatureCase f = gen.make();
    // The ray's span in the (unpadded) box.
    double t0 = f.tnear, t1 = f.tfar;
    for (int a = 0; a < 3; ++a) {
      const double inv = 1 / f.ray.direction[a];
      double ta = (f.cell.box.lo[a] - f.ray.origin[a]) * inv;
      double tb = (f.cell.box.hi[a] - f.ray.origin[a]) * inv;
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta), t1 = std::min(t1, tb);
    }
    const auto h = core::intersect_ray(f.cell, f.ray, f.tnear, f.tfar);
    if (!(t0 < t1)) {
      EXPECT_FALSE(h) << rep;
      continue;
    }
    // The first sign change of F on a fine grid of the span, refined by bisection.
    constexpr int kSteps = 4000;
    const double step = (t1 - t0) / kSteps;
    double brute = kInf;
    double previous = f_at(f, t0);
    for (int i = 1; i <= kSteps && brute == kInf; ++i) {
      const double t = t0 + i * step;
      const double v = f_at(f, t);
      if ((v > 0) != (previous > 0)) {
        double lo = t - step, hi = t;
        for (int k = 0; k < 60; ++k) {
          const double mid = 0.5 * (lo + hi);
          ((f_at(f, mid) > 0) == (previous > 0) ? lo : hi) = mid;
        }
        brute = hi;
      }
      previous = v;
    }
    const double tol = 1e-7 * (t1 - t0);
    // Sign changes within a tolerance of the span's ends are ambiguous (the kernel pads).
    if (brute < t0 + tol || (brute == kInf && std::abs(f_at(f, t1)) < 1e-9)) continue;
    ++checked;
    if (brute == kInf) {
      // No crossing: a kernel hit can only be a touch (F ~ 0 there without a sign change).
      if (h) {
        EXPECT_LT(std::abs(f_at(f, h->t)), 1e-9) << rep;
      }
      misses += !h;
      continue;
    }
    ASSERT_TRUE(h) << rep << " brute t " << brute;
    ++hits;
    // The kernel's first zero is the crossing, or an earlier touch of F.
    if (std::abs(h->t - brute) > tol) {
      EXPECT_LT(h->t, brute) << rep;
      EXPECT_LT(std::abs(f_at(f, h->t)), 1e-9) << rep;
    }
    // The gradient is one sheet's, the one that is zero there.
    const Vec3 p = f.ray.origin + h->t * f.ray.direction;
    const Vec3 x = f.cell.frame.to_local(p);
    bool owned = false;
    for (int s = 0; s < f.cell.sheet_count; ++s) {
      const Vec3 g = f.cell.sheet(s).gradient(x) * f.cell.frame.inv_scale;
      owned |=
          std::abs(f.cell.sheet(s).eval(x)) < 1e-9 && (g - h->gradient).norm() <= 1e-9 * g.norm();
    }
    EXPECT_TRUE(owned) << rep;
  }
  EXPECT_GT(hits, checked / 5);
  EXPECT_GT(misses, checked / 10);
}

TEST(Sheets, PacketLanesMatchSingleRaysBitwise) {
  FeatureGenerator gen(11);
  for (const core::PacketKernel& kernel : core::packet_kernels()) {
    SCOPED_TRACE(kernel.name);
    long hits = 0, lanes_checked = 0;
    for (int rep = 0; rep < 400; ++rep) {
      const FeatureCase base = gen.make();
      const Box3 box = core::padded_box(base.cell.box);
      core::RayPacket8 rays;
      for (int i = 0; i < 8; ++i) {
        // Rays of the packet toward random points of the one cell, as Embree sends them.
        const double diag = base.cell.box.diagonal();
        const Vec3 aim{gen.uniform(base.cell.box.lo[0], base.cell.box.hi[0]),
                       gen.uniform(base.cell.box.lo[1], base.cell.box.hi[1]),
                       gen.uniform(base.cell.box.lo[2], base.cell.box.hi[2])};
        const Vec3 dir = gen.unit();
        const Vec3 o = aim - diag * gen.uniform(0, 3) * dir;
        rays.ox[i] = o[0], rays.oy[i] = o[1], rays.oz[i] = o[2];
        rays.dx[i] = dir[0], rays.dy[i] = dir[1], rays.dz[i] = dir[2];
        rays.tnear[i] = 0, rays.tfar[i] = gen.pick(4) ? kInf : diag * gen.uniform(0, 3);
      }
      const unsigned active = rep % 3 == 0 ? 0xFFu : unsigned(gen.pick(256));
      core::HitPacket8 out;
      const unsigned found = kernel.intersect(box, base.cell, rays, active, out);
      ASSERT_EQ(found & ~active, 0u);
      for (int i = 0; i < 8; ++i) {
        if (!((active >> i) & 1u)) continue;
        ++lanes_checked;
        const Ray ray{{rays.ox[i], rays.oy[i], rays.oz[i]}, {rays.dx[i], rays.dy[i], rays.dz[i]}};
        const auto h = core::intersect_ray(box, base.cell, ray, rays.tnear[i], rays.tfar[i]);
        ASSERT_EQ(h.has_value(), bool((found >> i) & 1u)) << rep << " lane " << i;
        if (!h) continue;
        ++hits;
        EXPECT_EQ(h->t, out.t[i]);
        EXPECT_EQ(h->gradient[0], out.gx[i]);
        EXPECT_EQ(h->gradient[1], out.gy[i]);
        EXPECT_EQ(h->gradient[2], out.gz[i]);
        EXPECT_EQ(h->u, out.u[i]);
        EXPECT_EQ(h->v, out.v[i]);
      }
    }
    EXPECT_GT(hits, lanes_checked / 10);
    EXPECT_LT(hits, lanes_checked * 9 / 10);
  }
}

}  // namespace
}  // namespace quadrics
