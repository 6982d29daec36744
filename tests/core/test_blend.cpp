// The blended surface (core::Blend through CellSet): one function whichever cell is asked,
// continuous across faces, the cell's own quadric deep inside it, closed where the model is
// closed (even crossings, no leaks, no ghost hits) and per-face margins at T-junctions and
// missing neighbours, on the analytic models of tests/support and on hand-built cell sets.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <memory>
#include <optional>
#include <random>
#include <vector>

#include "quadric_core/cell_set.hpp"
#include "quadric_core/intersect.hpp"
#include "quadric_core/kdtree_tracer.hpp"
#include "quadric_core/model.hpp"
#include "test_support/analytic_models.hpp"

namespace quadrics {
namespace {

using core::CellSet;
using test::plane_cell;
constexpr double kInf = std::numeric_limits<double>::infinity();

// sphere_model's surface.
const Vec3 kCenter{0.5, 0.5, 0.5};
constexpr double kRadius = 0.35;

bool same_bits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}
bool same_bits(const Vec3& a, const Vec3& b) {
  return same_bits(a[0], b[0]) && same_bits(a[1], b[1]) && same_bits(a[2], b[2]);
}

Vec3 random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0, 1);
  for (;;) {
    const Vec3 v{n(rng), n(rng), n(rng)};
    if (v.norm() > 1e-3) return v.normalized();
  }
}

double uniform(std::mt19937_64& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

// A segment between two random points of a random cell's box.
struct CellSegment {
  std::uint32_t cell;
  Vec3 a, b;
  Vec3 at(double s) const { return a + s * (b - a); }
};
CellSegment random_cell_segment(const CellSet& set, std::mt19937_64& rng) {
  const std::uint32_t k = std::uint32_t(rng() % set.size());
  const Box3& box = set.cells()[k].surface.box;
  auto inside = [&] {
    return Vec3{uniform(rng, box.lo[0], box.hi[0]), uniform(rng, box.lo[1], box.hi[1]),
                uniform(rng, box.lo[2], box.hi[2])};
  };
  const Vec3 a = inside(), b = inside();
  return {k, a, b};
}

// The sign changes of f (CellSet::value) along the segment, found in `steps` equal steps and
// each bisected: their parameters in [0, 1], in order.
std::vector<double> sign_changes(const CellSet& set, const CellSegment& s, int steps) {
  auto f = [&](double t) { return set.value(s.cell, s.at(t)); };
  std::vector<double> zeros;
  for (int step = 0; step < steps; ++step) {
    double lo = double(step) / steps, hi = double(step + 1) / steps;
    const double f_lo = f(lo);
    if ((f_lo > 0) == (f(hi) > 0)) continue;
    for (int i = 0; i < 60; ++i)
      ((f(0.5 * (lo + hi)) > 0) == (f_lo > 0) ? lo : hi) = 0.5 * (lo + hi);
    zeros.push_back(0.5 * (lo + hi));
  }
  return zeros;
}

// The distinct face coordinates of the cells' boxes along each axis (the split planes).
struct Planes {
  std::vector<double> at[3];
  explicit Planes(const CellSet& set) {
    for (const core::LeafCell& c : set.cells())
      for (int a = 0; a < 3; ++a) {
        at[a].push_back(c.surface.box.lo[a]);
        at[a].push_back(c.surface.box.hi[a]);
      }
    for (auto& v : at) {
      std::sort(v.begin(), v.end());
      v.erase(std::unique(v.begin(), v.end()), v.end());
    }
  }
  double snap(int axis, double x) const {
    const auto& v = at[axis];
    auto it = std::lower_bound(v.begin(), v.end(), x);
    if (it == v.end()) return v.back();
    if (it != v.begin() && x - *(it - 1) < *it - x) --it;
    return *it;
  }
};

// `p` with `count` (1: a face, 2: an edge, 3: a corner) random coordinates snapped to planes.
Vec3 snap_some(const Planes& planes, Vec3 p, int count, std::mt19937_64& rng) {
  int axes[3] = {0, 1, 2};
  std::shuffle(axes, axes + 3, rng);
  for (int i = 0; i < count; ++i) p[axes[i]] = planes.snap(axes[i], p[axes[i]]);
  return p;
}

std::vector<std::uint32_t> containing(const CellSet& set, const Vec3& p) {
  std::vector<std::uint32_t> out;
  for (std::uint32_t k = 0; k < set.size(); ++k)
    if (set[k].surface.box.contains(p)) out.push_back(k);
  return out;
}

// A point near the sphere (within `shell` of it) on a face, edge or corner of the cells.
Vec3 near_sphere_on_planes(const Planes& planes, std::mt19937_64& rng, double shell) {
  const Vec3 p = kCenter + (kRadius + uniform(rng, -shell, shell)) * random_unit(rng);
  return snap_some(planes, p, 1 + int(rng() % 3), rng);
}

double sphere_distance(const Vec3& p) { return std::abs((p - kCenter).norm() - kRadius); }

// Every zero crossing along the ray (unit direction), front to back, from repeated queries with
// tnear advanced past each hit.
std::vector<double> crossings(const core::KdTreeTracer& tracer, const Ray& ray, double tfar) {
  std::vector<double> ts;
  double tnear = 0;
  while (ts.size() < 64) {
    const auto hit = tracer.intersect(ray, tnear, tfar);
    if (!hit) break;
    ts.push_back(hit->t);
    tnear = hit->t + 1e-9;
  }
  return ts;
}

// The nearest hit over every cell of a (small) set: no kD-tree involved.
std::optional<core::QuadricHit> nearest_hit(const CellSet& set, const Ray& ray, double tnear = 0,
                                            double tfar = kInf) {
  std::optional<core::QuadricHit> best;
  for (std::uint32_t k = 0; k < set.size(); ++k)
    if (auto h = set.intersect(k, ray, tnear, best ? best->t : tfar)) best = h;
  return best;
}

// ---------------------------------------------------------------------------------------------
// One function: faces, edges and corners shared by several cells.

void expect_face_agreement(const core::Model& model, std::uint64_t seed) {
  const auto set = CellSet::cut(model);
  ASSERT_NE(set->blend(), nullptr);
  const Planes planes(*set);
  std::mt19937_64 rng(seed);
  int compared[4] = {0, 0, 0, 0};  // by number of snapped coordinates
  int value_differs = 0, gradient_differs = 0;
  for (int n = 0; n < 20000; ++n) {
    const int snapped = 1 + n % 3;
    const Vec3 p0 = kCenter + (kRadius + uniform(rng, -0.02, 0.02)) * random_unit(rng);
    const Vec3 p = snap_some(planes, p0, snapped, rng);
    const auto cells = containing(*set, p);
    if (cells.size() < 2) continue;
    ++compared[snapped];
    const double v = set->value(cells[0], p);
    const Vec3 g = set->gradient(cells[0], p);
    ASSERT_TRUE(std::isfinite(v));
    for (std::size_t i = 1; i < cells.size(); ++i) {
      value_differs += !same_bits(set->value(cells[i], p), v);
      gradient_differs += !same_bits(set->gradient(cells[i], p), g);
    }
  }
  std::printf("faces %d, edges %d, corners %d shared points compared\n", compared[1], compared[2],
              compared[3]);
  EXPECT_GT(compared[1], 1000);
  EXPECT_GT(compared[2], 1000);
  EXPECT_GT(compared[3], 1000);
  EXPECT_EQ(value_differs, 0);
  EXPECT_EQ(gradient_differs, 0);
}

TEST(Blend, ValueAndGradientOnSharedFacesEdgesCornersAreBitwiseEqual) {
  expect_face_agreement(test::sphere_model(9), 1);
  expect_face_agreement(test::sphere_model(12), 2);
  expect_face_agreement(test::two_surface_model(10), 3);
}

// Across a face, f keeps its sign (unless it is ~0 there) and its gradient moves by O(step):
// steps 100 times smaller change it ~100 times less. The clipped set fails the same measure.
struct Jumps {
  int points = 0, sign_breaks = 0;
  double worst_ratio = 0;  // max over points of |dg(small step)| / |dg(large step)|
  double worst_jump = 0;   // max |dg(small step)| / |g|
};

Jumps face_jumps(const CellSet& set, std::uint64_t seed) {
  const Planes planes(set);
  std::mt19937_64 rng(seed);
  Jumps j;
  constexpr double kLarge = 1e-5, kSmall = 1e-7;
  for (int n = 0; n < 20000 && j.points < 3000; ++n) {
    const Vec3 p0 = kCenter + (kRadius + uniform(rng, -0.03, 0.03)) * random_unit(rng);
    const int axis = int(rng() % 3);
    Vec3 p = p0;
    p[axis] = planes.snap(axis, p0[axis]);
    // The cells on both sides of the face, found by points just off it.
    auto off = [&](double step) {
      Vec3 q = p;
      q[axis] += step;
      return q;
    };
    const auto below = containing(set, off(-kLarge)), above = containing(set, off(kLarge));
    if (below.size() != 1 || above.size() != 1 || below[0] == above[0]) continue;
    const std::uint32_t lo = below[0], hi = above[0];
    // A filler's box holds no data: f is the fitted cells' blend as far as they weigh, and the
    // filler's constant (gradient 0) beyond; the measure is about faces between fitted cells.
    if (set[lo].surface.kind == core::CellKind::Filler ||
        set[hi].surface.kind == core::CellKind::Filler)
      continue;
    ++j.points;
    const Vec3 g_large = set.gradient(hi, off(kLarge)) - set.gradient(lo, off(-kLarge));
    const Vec3 g_small = set.gradient(hi, off(kSmall)) - set.gradient(lo, off(-kSmall));
    const Vec3 g = set.gradient(lo, p);
    j.worst_jump = std::max(j.worst_jump, g_small.norm() / g.norm());
    j.worst_ratio = std::max(j.worst_ratio, g_small.norm() / std::max(g_large.norm(), 1e-300));
    const double v_lo = set.value(lo, off(-kSmall)), v_hi = set.value(hi, off(kSmall));
    // |numerator| <= 8 |f| and |f(p +- step)| <= 2 step |grad f| when f changes sign here.
    if ((v_lo > 0) != (v_hi > 0) && std::abs(v_lo) + std::abs(v_hi) > 32 * kSmall * g.norm())
      ++j.sign_breaks;
  }
  return j;
}

TEST(Blend, SignAndGradientAreContinuousAcrossFaces) {
  for (const bool two_surfaces : {false, true}) {
    const core::Model model = two_surfaces ? test::two_surface_model(10) : test::sphere_model(9);
    const Jumps b = face_jumps(*CellSet::cut(model), 7);
    std::printf("blended: %d face points, worst small/large step ratio %.3g, jump %.3g\n", b.points,
                b.worst_ratio, b.worst_jump);
    EXPECT_GT(b.points, 1000);
    EXPECT_EQ(b.sign_breaks, 0);
    EXPECT_LT(b.worst_ratio, 0.05);  // 0.01 for a C1 function
    EXPECT_LT(b.worst_jump, 1e-3);
    if (!two_surfaces) continue;  // the clipped sphere's cells are one function: continuous too
    // The measure sees the clipped seam between the two surfaces.
    const Jumps c = face_jumps(*CellSet::cut(model, std::nullopt, false), 7);
    std::printf("clipped: worst small/large step ratio %.3g, jump %.3g\n", c.worst_ratio,
                c.worst_jump);
    EXPECT_GT(c.worst_ratio, 0.5);
    EXPECT_GT(c.worst_jump, 0.1);
  }
}

// ---------------------------------------------------------------------------------------------
// Deep inside a cell: the cell's own quadric.

// The ray's span [t0, t1] inside `box` (false if it misses).
bool span_in(const Box3& box, const Ray& ray, double& t0, double& t1) {
  t0 = -kInf, t1 = kInf;
  for (int a = 0; a < 3; ++a) {
    const double inv = 1 / ray.direction[a];
    double ta = (box.lo[a] - ray.origin[a]) * inv, tb = (box.hi[a] - ray.origin[a]) * inv;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta), t1 = std::min(t1, tb);
  }
  return t0 < t1;
}

Box3 box(Vec3 lo, Vec3 hi) { return {lo, hi}; }

// Whether q lies on a face of the union of the set's boxes (the root box): where the blend caps
// f < 0 (Blend::root_faces), so a sheet that runs out of the boxes stays closed.
bool on_root_face(const CellSet& set, const Vec3& q) {
  Box3 root;
  for (const core::LeafCell& c : set.cells()) root.extend(c.surface.box);
  for (int a = 0; a < 3; ++a)
    if (std::abs(q[a] - root.lo[a]) < 1e-12 || std::abs(q[a] - root.hi[a]) < 1e-12) return true;
  return false;
}

// A sphere in cell A = [0, 1]^3 and planes in its neighbours across x = 1 and y = 1: A's core
// box ([0, 0.6] x [0, 0.6] x [0, 1] with margins of 0.4) holds a part of the sphere, and the
// neighbours' cores parts of their planes.
std::shared_ptr<const CellSet> core_test_set() {
  core::LeafCell a;
  a.surface.box = box({0, 0, 0}, {1, 1, 1});
  a.surface.kind = core::CellKind::General;
  a.surface.frame.center = a.surface.box.center();
  a.surface.frame.inv_scale = 2;
  a.surface.quadric =
      test::in_frame(test::ellipsoid({0.45, 0.4, 0.5}, {0.3, 0.3, 0.3}), a.surface.frame);
  std::vector<core::LeafCell> cells{a, plane_cell(box({1, 0, 0}, {2, 1, 1}), {0, 0, 1}, 0.5),
                                    plane_cell(box({0, 1, 0}, {1, 2, 1}), {0, 0, 1}, 0.5)};
  return std::make_shared<const CellSet>(cells, core::ModelTransform{});
}

TEST(Blend, CoreBoxIsTheCellsOwnQuadric) {
  const auto set = core_test_set();
  const core::Blend& blend = *set->blend();
  std::mt19937_64 rng(11);
  int cores = 0, values = 0, hits = 0, t_bitwise = 0;
  double worst_dt = 0, worst_normal = 0;
  for (std::uint32_t k = 0; k < set->size(); ++k) {
    const Box3& core = blend.core_box(k);
    if (core.is_empty() || core.smallest_extent() <= 0) continue;
    ++cores;
    EXPECT_TRUE(set->cells()[k].surface.box.contains(core));
    const core::ClippedQuadric& q = set->cells()[k].surface;
    for (int n = 0; n < 2000; ++n) {
      const Vec3 p{uniform(rng, core.lo[0], core.hi[0]), uniform(rng, core.lo[1], core.hi[1]),
                   uniform(rng, core.lo[2], core.hi[2])};
      ASSERT_TRUE(same_bits(set->value(k, p), q.eval(p) / q.frame.inv_scale)) << "cell " << k;
      ++values;
      // A ray through p restricted to its span in the core box.
      const Ray ray{p, random_unit(rng)};
      double t0, t1;
      if (!span_in(core, ray, t0, t1)) continue;
      // Off the core's ends, which may lie on the root box's faces (where f < 0 is a cap).
      t0 = std::nextafter(t0, t1), t1 = std::nextafter(t1, t0);
      const auto own = core::intersect_ray(set->padded_boxes()[k], q, ray, t0, t1);
      const auto blended = set->intersect(k, ray, t0, t1);
      ASSERT_EQ(own.has_value(), blended.has_value()) << "cell " << k << " ray " << n;
      if (!own) continue;
      ++hits;
      t_bitwise += same_bits(own->t, blended->t);
      worst_dt = std::max(worst_dt, std::abs(own->t - blended->t));
      worst_normal = std::max(worst_normal,
                              (own->gradient.normalized() - blended->gradient.normalized()).norm());
    }
  }
  std::printf(
      "%d core boxes, %d values, %d hits (%d with bitwise equal t), worst |dt| %.3g, "
      "worst normal difference %.3g\n",
      cores, values, hits, t_bitwise, worst_dt, worst_normal);
  EXPECT_EQ(cores, 3);
  EXPECT_GT(hits, 1000);
  EXPECT_LT(worst_dt, 1e-12);
  EXPECT_LT(worst_normal, 1e-12);
}

// blend.hpp: "Deep inside a cell (its core box ...) f is that cell's own quadric and is traced
// by the quadratic formula". Then a ray span inside the core box (one piece, covered by the
// cell alone) gives the clipped kernel's hit bit for bit.
TEST(Blend, CoreBoxHitsAreTheClippedKernelsBitwise) {
  const auto set = core_test_set();
  std::mt19937_64 rng(12);
  int hits = 0, differ = 0;
  for (std::uint32_t k = 0; k < set->size(); ++k) {
    const Box3& core = set->blend()->core_box(k);
    if (core.is_empty() || core.smallest_extent() <= 0) continue;
    for (int n = 0; n < 500; ++n) {
      const Vec3 p{uniform(rng, core.lo[0], core.hi[0]), uniform(rng, core.lo[1], core.hi[1]),
                   uniform(rng, core.lo[2], core.hi[2])};
      const Ray ray{p, random_unit(rng)};
      double t0, t1;
      if (!span_in(core, ray, t0, t1)) continue;
      // Off the core's ends, which may lie on the root box's faces (where f < 0 is a cap).
      t0 = std::nextafter(t0, t1), t1 = std::nextafter(t1, t0);
      const auto own =
          core::intersect_ray(set->padded_boxes()[k], set->cells()[k].surface, ray, t0, t1);
      const auto blended = set->intersect(k, ray, t0, t1);
      if (!own || !blended) continue;
      ++hits;
      differ += !same_bits(own->t, blended->t);
    }
  }
  EXPECT_GT(hits, 100);
  EXPECT_EQ(differ, 0) << "of " << hits << " hits in core boxes";
}

// The plugin's packet lanes enter through intersect_region_tested once region_may_hit has passed
// them: the same hits, bit for bit, as intersect_region (which runs the first test itself).
TEST(Blend, IntersectTestedGivesIntersectsBitsOnRaysThatPassTheFirstTest) {
  const auto set = CellSet::cut(test::sphere_model(9));
  const core::Blend& blend = *set->blend();
  std::mt19937_64 rng(21);
  int passed = 0, hits = 0, differ = 0;
  for (int n = 0; n < 4000; ++n) {
    const Vec3 o = kCenter + uniform(rng, 0.5, 1.2) * random_unit(rng);
    const Vec3 d = (kCenter + 0.4 * random_unit(rng) - o).normalized();
    const core::LaneRay<double> r{o[0], o[1], o[2], d[0], d[1], d[2], 0, kInf};
    for (std::uint32_t i = 0; i < blend.regions().size(); ++i) {
      double t0, t1;
      if (!core::region_may_hit(blend, set->cells().data(), i, r, true, t0, t1)) continue;
      ++passed;
      core::LaneHit<double> a, b;
      const bool hit_a = set->intersect_region(i, r, a),
                 hit_b = set->intersect_region(i, r, b, true);
      if (hit_a != hit_b) {
        ++differ;
        continue;
      }
      if (!hit_a) continue;
      ++hits;
      differ += !same_bits(a.t, b.t) || !same_bits(a.gx, b.gx) || !same_bits(a.gy, b.gy) ||
                !same_bits(a.gz, b.gz) || !same_bits(a.u, b.u) || !same_bits(a.v, b.v);
    }
  }
  EXPECT_GT(passed, 1000);
  EXPECT_GT(hits, 500);
  EXPECT_EQ(differ, 0) << "of " << passed << " region queries that passed the first test";
}

// ---------------------------------------------------------------------------------------------
// A closed model stays closed.

TEST(Blend, RaysThroughTheModelCrossAnEvenNumberOfTimes) {
  for (int depth : {6, 9, 12}) {
    const core::Model model = test::sphere_model(depth);
    const core::KdTreeTracer tracer(model, CellSet::cut(model));
    std::mt19937_64 rng(100 + depth);
    int rays = 0, odd = 0, wrong_count = 0, two = 0;
    for (int n = 0; n < 5000; ++n) {
      const Vec3 origin = kCenter + 2.0 * random_unit(rng);
      const Vec3 target =
          kCenter + Vec3{uniform(rng, -0.4, 0.4), uniform(rng, -0.4, 0.4), uniform(rng, -0.4, 0.4)};
      const Ray ray{origin, (target - origin).normalized()};
      const std::vector<double> ts = crossings(tracer, ray, 4.0);
      ++rays;
      odd += ts.size() % 2;
      // The analytic count, away from tangency.
      const double d = (kCenter - origin).cross(ray.direction).norm();
      if (std::abs(d - kRadius) > 1e-6) wrong_count += int(ts.size()) != (d < kRadius ? 2 : 0);
      two += ts.size() == 2;
    }
    std::printf("depth %d: %d rays, %d with 2 crossings, %d odd, %d wrong count\n", depth, rays,
                two, odd, wrong_count);
    EXPECT_GT(two, rays / 4);
    EXPECT_EQ(odd, 0) << "depth " << depth;
    EXPECT_EQ(wrong_count, 0) << "depth " << depth;
  }
}

// Rays from inside the sphere toward the cells' faces, edges and corners near the surface, and
// grazing ones from just inside it: every one must leave through the surface.
struct LeakCount {
  int rays = 0, leaks = 0, ghosts = 0;
  double worst_distance = 0;
};

// `tolerance`: how far the cells' spheres are from the radius-0.35 one (the jitter), so how far
// a hit may lie from it (a zero of the blend lies between the cells' spheres) and how deep
// below it the origins must be to be inside every cell's sphere.
LeakCount shoot_from_inside(const core::Model& model, bool blend, int count, std::uint64_t seed,
                            double tolerance = 1e-9) {
  const auto set = CellSet::cut(model, std::nullopt, blend);
  const core::KdTreeTracer tracer(model, set);
  const Planes planes(*set);
  std::mt19937_64 rng(seed);
  LeakCount c;
  for (int n = 0; n < count; ++n) {
    Vec3 origin, direction;
    switch (n % 4) {
      case 0:  // from deep inside toward a face, edge or corner near the surface
      case 1: {
        origin = kCenter + uniform(rng, 0, 0.3) * random_unit(rng);
        const Vec3 target = near_sphere_on_planes(planes, rng, 0.01);
        direction = target - origin;
        if (n % 4 == 1) direction += 1e-9 * random_unit(rng);  // just beside it
        break;
      }
      case 2: {  // from a face, edge or corner point just inside, any direction
        do origin = near_sphere_on_planes(planes, rng, 0.01);
        while (!((origin - kCenter).norm() < kRadius - tolerance));
        direction = random_unit(rng);
        break;
      }
      default: {  // grazing: from just below the surface, nearly tangent
        const Vec3 u = random_unit(rng);
        const double depth = tolerance + std::pow(10.0, -uniform(rng, 2, 8));
        origin = kCenter + (kRadius - depth) * u;
        if (rng() % 2) origin = snap_some(planes, origin, 1 + int(rng() % 2), rng);
        if (!((origin - kCenter).norm() < kRadius - tolerance))
          origin = kCenter + (kRadius - depth) * u;
        Vec3 tangent = random_unit(rng);
        tangent -= tangent.dot(u) * u;
        direction = tangent.normalized() - std::pow(10.0, -uniform(rng, 0, 6)) * u;
        break;
      }
    }
    const Ray ray{origin, direction.normalized()};
    ++c.rays;
    const auto hit = tracer.intersect(ray, 0, kInf);
    if (!hit) {
      ++c.leaks;
      continue;
    }
    const double distance = sphere_distance(origin + hit->t * ray.direction);
    c.worst_distance = std::max(c.worst_distance, distance);
    c.ghosts += distance > tolerance;
  }
  return c;
}

TEST(Blend, NoLeaksFromInsideTheSphere) {
  for (int depth : {6, 9, 12}) {
    const core::Model model = test::sphere_model(depth);
    const int rays = depth == 9 ? 100000 : 30000;
    const LeakCount b = shoot_from_inside(model, true, rays, 40 + depth);
    const LeakCount c = shoot_from_inside(model, false, rays, 40 + depth);
    std::printf("depth %d: %d rays, blended %d leaks (%.3f%%), clipped %d leaks (%.3f%%)\n", depth,
                b.rays, b.leaks, 100.0 * b.leaks / b.rays, c.leaks, 100.0 * c.leaks / c.rays);
    EXPECT_EQ(b.leaks, 0) << "depth " << depth;
  }
}

// Cells that disagree (each its own sphere, as fits do): the clipped surface cracks at the
// faces, the blended one must not.
TEST(Blend, NoLeaksFromInsideAJitteredSphere) {
  for (const auto& [depth, jitter] :
       {std::pair{9, 1e-3}, std::pair{12, 1e-3}, std::pair{12, 1e-5}}) {
    const core::Model model = test::jittered_sphere_model(depth, jitter);
    const int rays = depth == 9 ? 100000 : 30000;
    const LeakCount b = shoot_from_inside(model, true, rays, 50 + depth, jitter + 1e-9);
    const LeakCount c = shoot_from_inside(model, false, rays, 50 + depth, jitter + 1e-9);
    std::printf(
        "depth %d, jitter %g: %d rays, blended %d leaks (%.3f%%) %d ghosts, clipped %d "
        "leaks (%.3f%%) %d ghosts\n",
        depth, jitter, b.rays, b.leaks, 100.0 * b.leaks / b.rays, b.ghosts, c.leaks,
        100.0 * c.leaks / c.rays, c.ghosts);
    EXPECT_EQ(b.leaks, 0) << "depth " << depth << " jitter " << jitter;
    EXPECT_EQ(b.ghosts, 0) << "depth " << depth << " jitter " << jitter;
    EXPECT_GT(c.leaks, 0) << "the clipped cells should crack (else the rays miss the faces)";
  }
}

TEST(Blend, HitsLieOnTheAnalyticSurface) {
  for (int depth : {6, 9, 12}) {
    const LeakCount b = shoot_from_inside(test::sphere_model(depth), true, 20000, 70 + depth);
    std::printf("depth %d: %d hits, worst distance to the sphere %.3g\n", depth, b.rays - b.leaks,
                b.worst_distance);
    EXPECT_EQ(b.ghosts, 0) << "depth " << depth;
  }
  // Two surfaces: a zero of a positive combination of the cells' functions lies where they
  // disagree in sign or on one of them; the blend never invents a surface elsewhere.
  const test::AnalyticQuadric a = test::ellipsoid({0.45, 0.5, 0.5}, {0.3, 0.3, 0.3});
  const test::AnalyticQuadric b = test::ellipsoid({0.55, 0.5, 0.5}, {0.4, 0.25, 0.3});
  const core::Model model = test::two_surface_model(10);
  const core::KdTreeTracer tracer(model, CellSet::cut(model));
  std::mt19937_64 rng(5);
  int hits = 0, ghosts = 0, in_band = 0;
  for (int n = 0; n < 30000; ++n) {
    const Vec3 origin = kCenter + 2.0 * random_unit(rng);
    const Vec3 target{uniform(rng, 0.4, 0.6), uniform(rng, 0.2, 0.8), uniform(rng, 0.2, 0.8)};
    const Ray ray{origin, (target - origin).normalized()};
    for (const double t : crossings(tracer, ray, 4.0)) {
      const Vec3 p = origin + t * ray.direction;
      ++hits;
      const double fa = a.eval(p), fb = b.eval(p);
      in_band += (fa > 0) != (fb > 0);
      ghosts += (fa > 0) == (fb > 0) && std::min(std::abs(fa), std::abs(fb)) > 1e-9;
    }
  }
  std::printf("two surfaces: %d hits, %d between the two\n", hits, in_band);
  EXPECT_GT(in_band, 100);
  EXPECT_EQ(ghosts, 0);
}

// ---------------------------------------------------------------------------------------------
// Hand-built sets: T-junctions, missing neighbours, two planes.

TEST(Blend, TJunctionReproducesAPlaneWithPerFaceMargins) {
  const Vec3 n{0.1, 0.05, 1.0};
  const double c = 0.35;  // z from 0.15 to 0.35 over the cells: below z = 0.5
  std::vector<core::LeafCell> cells{plane_cell(box({0, 0, 0}, {1, 1, 1}), n, c)};
  for (double y : {0.0, 0.5})
    for (double z : {0.0, 0.5})
      cells.push_back(plane_cell(box({1, y, z}, {1.5, y + 0.5, z + 0.5}), n, c));
  const CellSet set(cells, {});
  const core::Blend& blend = *set.blend();
  // Margins: the big cell reaches a quarter of the small ones into them, and they as far back.
  const double small_margin = core::Blend::kMarginFraction * 0.5;
  EXPECT_EQ(blend.grown_box(0).hi[0], 1 + small_margin);
  EXPECT_EQ(blend.inner_box(0).hi[0], 1 - small_margin);
  EXPECT_EQ(blend.grown_box(0).lo[0], -core::Blend::kMarginFraction);  // no neighbour: its own
  for (std::uint32_t k = 1; k < 5; ++k) {
    EXPECT_LE(blend.grown_box(0).hi[0] - 1,
              core::Blend::kMarginFraction * set[k].surface.box.extent(0));
    EXPECT_EQ(blend.grown_box(k).lo[0], 1 - small_margin);
    const auto nb = blend.neighbors(k);
    EXPECT_TRUE(std::find(nb.begin(), nb.end(), 0u) != nb.end()) << k;
  }
  EXPECT_EQ(blend.neighbors(0).size(), 4u);

  std::mt19937_64 rng(3);
  int sign_errors = 0, misses = 0, off_plane = 0, tilted = 0;
  double worst = 0;
  for (int i = 0; i < 20000; ++i) {
    // Points in the band around the junction and anywhere.
    const double x = i % 2 ? uniform(rng, 0.8, 1.2) : uniform(rng, 0, 1.5);
    const Vec3 p{x, uniform(rng, 0, 1), uniform(rng, 0, 1)};
    const auto in = containing(set, p);
    ASSERT_FALSE(in.empty());
    const double exact = n.dot(p) - c;
    if (std::abs(exact) > 1e-12)
      for (std::uint32_t k : in) sign_errors += (set.value(k, p) > 0) != (exact > 0);
    // A ray through p from above, vertical or slanted.
    Vec3 d{0, 0, -1};
    if (i % 3 == 0) d = Vec3{uniform(rng, -1, 1), uniform(rng, -1, 1), -1}.normalized();
    const Ray ray{p - 3 * d, d};
    const auto hit = nearest_hit(set, ray);
    const Vec3 q = ray.origin + (hit ? hit->t : 0) * d;
    const bool inside_union = q[0] >= 0 && q[0] <= 1.5 && q[1] >= 0 && q[1] <= 1;
    if (!hit) {
      // Slanted rays may leave the union of the boxes before reaching the plane.
      double t = (c - n.dot(ray.origin)) / n.dot(d);
      const Vec3 on = ray.origin + t * d;
      misses += on[0] >= 0 && on[0] <= 1.5 && on[1] >= 0 && on[1] <= 1;
      continue;
    }
    if (on_root_face(set, q)) {
      // A slanted ray entering the boxes through a side below the plane: the cap.
      EXPECT_LT(n.dot(q) - c, 0);
      continue;
    }
    EXPECT_TRUE(inside_union);
    const double distance = std::abs(n.dot(q) - c) / n.norm();
    worst = std::max(worst, distance);
    off_plane += distance > 1e-9;
    tilted += (hit->gradient.normalized() - n.normalized()).norm() > 1e-9;
  }
  std::printf("T-junction: worst distance to the plane %.3g\n", worst);
  EXPECT_EQ(sign_errors, 0);
  EXPECT_EQ(misses, 0);
  EXPECT_EQ(off_plane, 0);
  EXPECT_EQ(tilted, 0);
}

// A big cell's face against 200 thin cells holding another plane: a ray along the face, in the
// band, meets more cells than one search could hold (64); the thin cells' planes cut the big
// cell into regions, each weighed on by a few of them.
// Its hit is f's first zero found by marching and bisecting f itself (CellSet::value, which sums
// every neighbour).
TEST(Blend, RayAlongAFaceOfManySmallCellsFindsTheBlendedZero) {
  const Vec3 n{0, 0.05, 1};
  std::vector<core::LeafCell> cells{plane_cell(box({0, 0, 0}, {1, 1, 1}), n, 0.5)};
  for (int i = 0; i < 200; ++i)
    cells.push_back(plane_cell(box({1, i / 200.0, 0}, {1.02, (i + 1) / 200.0, 1}), n, 0.53));
  const CellSet set(cells, {});
  ASSERT_GT(set.blend()->neighbors(0).size(), 64u);
  std::mt19937_64 rng(5);
  int misses = 0, compared = 0;
  double worst = 0;
  for (int i = 0; i < 100; ++i) {
    // Along y (across the small cells), inside the big cell near its face, slightly downward.
    const Vec3 o{1 - uniform(rng, 0, 0.004), 0.001, uniform(rng, 0.52, 0.6)};
    const Vec3 d = Vec3{0, 1, -uniform(rng, 0.05, 0.3)}.normalized();
    const Ray ray{o, d};
    // The reference: march f (in cell 0, whose box holds the whole path until x or y leaves it).
    auto f = [&](double t) { return set.value(0, o + t * d); };
    double t_ref = -1;
    for (double t = 0, step = 2.5e-4; o[1] + (t + step) * d[1] < 1 && o[2] + t * d[2] > 0;
         t += step) {
      if ((f(t) > 0) == (f(t + step) > 0)) continue;
      double lo = t, hi = t + step;
      for (int k = 0; k < 60; ++k)
        ((f(0.5 * (lo + hi)) > 0) == (f(lo) > 0) ? lo : hi) = 0.5 * (lo + hi);
      t_ref = 0.5 * (lo + hi);
      break;
    }
    if (t_ref < 0) continue;
    const auto hit = set.intersect(0, ray, 0, kInf);
    if (!hit) {
      ++misses;
      continue;
    }
    ++compared;
    worst = std::max(worst, std::abs(hit->t - t_ref));
  }
  std::printf("many small cells: %d hits compared, worst |t - t_ref| %.3g\n", compared, worst);
  EXPECT_GT(compared, 60);
  EXPECT_EQ(misses, 0);
  EXPECT_LT(worst, 1e-9);
}

// The search's hit against f itself on curved cells (a jittered sphere: its bands blend up to
// eight quadrics, polynomials of degree 11): along random segments inside one cell, the first
// sign change of f (CellSet::value, marched in 2000 steps, then bisected) is the hit to 1e-9 of
// the segment, and a segment with no sign change has no hit. Newton steps that stopped short of
// the root (at |g| within 1e-6 of its coefficients' sum, say) are off by 1e-6.
TEST(Blend, HitsAreTheFirstSignChangeOfFOnCurvedCells) {
  const auto set = CellSet::cut(test::jittered_sphere_model(6, 0.01));
  std::mt19937_64 rng(47);
  int compared = 0, wrong = 0, skipped = 0;
  double worst = 0;
  for (int n = 0; n < 3000; ++n) {
    const CellSegment seg = random_cell_segment(*set, rng);
    const std::vector<double> zeros = sign_changes(*set, seg, 2000);
    const auto hit = set->intersect(seg.cell, Ray{seg.a, seg.b - seg.a}, 0, 1);
    if (zeros.size() > 1) {
      ++skipped;  // a grazing pair, or two crossings: the first may be missed by the march
      continue;
    }
    if (zeros.empty()) {
      wrong += hit.has_value();
      continue;
    }
    ++compared;
    if (!hit) {
      ++wrong;
      continue;
    }
    worst = std::max(worst, std::abs(hit->t - zeros[0]));
  }
  std::printf("curved cells: %d crossings compared (%d skipped), worst |t - t_ref| %.3g\n",
              compared, skipped, worst);
  EXPECT_GT(compared, 300);
  EXPECT_EQ(wrong, 0);
  EXPECT_LT(worst, 1e-9);
}

TEST(Blend, MarginIsTheSmallestOfAllNeighboursOnAFace) {
  // The big cell against small cells of two sizes: one margin for the whole face.
  const Vec3 n{0, 0, 1};
  std::vector<core::LeafCell> cells{plane_cell(box({0, 0, 0}, {1, 1, 1}), n, 0.3),
                                    plane_cell(box({1, 0, 0}, {1.5, 1, 1}), n, 0.3),
                                    plane_cell(box({1, 0, 0}, {1.2, 1, 1}), n, 0.3)};
  cells[1].surface.box.lo[1] = 0.5;  // x in [1, 1.5], y in [0.5, 1]
  cells[1] = plane_cell(cells[1].surface.box, n, 0.3);
  cells[2].surface.box.hi[1] = 0.5;  // x in [1, 1.2], y in [0, 0.5]
  cells[2] = plane_cell(cells[2].surface.box, n, 0.3);
  const CellSet set(cells, {});
  const core::Blend& blend = *set.blend();
  EXPECT_DOUBLE_EQ(blend.grown_box(0).hi[0], 1 + core::Blend::kMarginFraction * 0.2);
  EXPECT_DOUBLE_EQ(blend.grown_box(1).lo[0], 1 - core::Blend::kMarginFraction * 0.5);
  EXPECT_DOUBLE_EQ(blend.grown_box(2).lo[0], 1 - core::Blend::kMarginFraction * 0.2);
  // The two small cells touch across y = 0.5 too (overlapping in x on [1, 1.2]).
  EXPECT_DOUBLE_EQ(blend.grown_box(1).lo[1], 0.5 - core::Blend::kMarginFraction * 0.5);
  for (std::uint32_t k = 0; k < 3; ++k)
    for (int a = 0; a < 3; ++a) {
      EXPECT_LE(blend.inner_box(k).lo[a], blend.inner_box(k).hi[a]) << k << " " << a;
      EXPECT_LE(blend.grown_box(k).lo[a], set[k].surface.box.lo[a]);
      EXPECT_GE(blend.grown_box(k).hi[a], set[k].surface.box.hi[a]);
    }
}

TEST(Blend, SurfaceEndsAtTheFaceOfAMissingNeighbour) {
  const Vec3 n{0, 0, 1};
  const std::vector<core::LeafCell> cells{
      plane_cell(box({0, 0, 0}, {1, 1, 1}), n, 0.5), plane_cell(box({1, 0, 0}, {2, 1, 1}), n, 0.5),
      plane_cell(box({0, 1, 0}, {1, 2, 1}), n, 0.5, core::CellKind::Empty)};
  const CellSet set(cells, {});
  ASSERT_EQ(set.size(), 2u);
  std::mt19937_64 rng(9);
  int misses = 0, hits_in_missing = 0, off_plane = 0;
  for (int i = 0; i < 20000; ++i) {
    // y up to and across the missing cell's face; x across the A | B face.
    const double y = i % 4 == 0 ? 1.0 : i % 2 ? uniform(rng, 0.9, 1.1) : uniform(rng, 0, 2);
    const Vec3 p{uniform(rng, 0, 2), y, 0.5};
    Vec3 d{0, 0, -1};
    if (i % 3 == 0) d = Vec3{uniform(rng, -0.3, 0.3), uniform(rng, -0.3, 0.3), -1}.normalized();
    const Ray ray{p - 2 * d, d};
    const auto hit = nearest_hit(set, ray);
    if (hit) {
      const Vec3 q = ray.origin + hit->t * d;
      hits_in_missing += q[1] > 1 + 1e-12;
      // Slanted rays entering the boxes through a side below the plane hit its cap.
      off_plane += std::abs(q[2] - 0.5) > 1e-9 && !(on_root_face(set, q) && q[2] < 0.5);
    } else {
      // Must hit where the ray meets the plane inside the non-empty boxes: on the missing
      // cell's face for vertical rays (exact), a rounding away from it for slanted ones (their
      // crossing point o + t d rounds to either side of the face, and the blend searches the
      // exact box: the sheet's end).
      const Vec3 on = ray.origin + (0.5 - ray.origin[2]) / d[2] * d;
      misses += d[1] == 0 ? y <= 1 : on[1] <= 1 - 1e-12;
    }
  }
  EXPECT_EQ(misses, 0) << "a ray onto a non-empty cell's plane missed";
  EXPECT_EQ(hits_in_missing, 0) << "a hit inside the missing cell's box";
  EXPECT_EQ(off_plane, 0);
  // Values: defined (finite) on the non-empty boxes.
  for (const Vec3& p : {Vec3{0.5, 1.0, 0.7}, Vec3{1.0, 1.0, 0.3}, Vec3{0.99, 0.999, 0.5}}) {
    EXPECT_TRUE(std::isfinite(set.value(0, p)));
    EXPECT_EQ(set.value(0, p) > 0, p[2] > 0.5);
  }
}

double smoothstep(double u) {
  u = std::clamp(u, 0.0, 1.0);
  return u * u * (3 - 2 * u);
}

TEST(Blend, TwoPlanesJoinContinuouslyAcrossTheBand) {
  // z = 0.5 in A, z = 0.52 in B, equal cells: the ramps are mirror images, their weights sum to
  // 1 in the band x in [1 - m, 1 + m] (m the margin), so the blended surface is
  // z = 0.5 + 0.02 S((x - 1 + m) / 2m).
  const std::vector<core::LeafCell> cells{plane_cell(box({0, 0, 0}, {1, 1, 1}), {0, 0, 1}, 0.5),
                                          plane_cell(box({1, 0, 0}, {2, 1, 1}), {0, 0, 1}, 0.52)};
  const CellSet set(cells, {});
  constexpr double m = core::Blend::kMarginFraction;
  auto surface_z = [](double x) { return 0.5 + 0.02 * smoothstep((x - 1 + m) / (2 * m)); };
  // A dense fan in the plane y = 0.4 from above the seam.
  const Vec3 eye{1.0, 0.4, 1.5};
  int misses = 0;
  double worst = 0, largest_step = 0, last_z = 0.5;
  constexpr int kFan = 20001;
  for (int i = 0; i < kFan; ++i) {
    const Vec3 target{0.6 + 0.8 * i / (kFan - 1), 0.4, 0.5};
    const Ray ray{eye, (target - eye).normalized()};
    const auto hit = nearest_hit(set, ray);
    if (!hit) {
      ++misses;
      continue;
    }
    const Vec3 q = eye + hit->t * ray.direction;
    worst = std::max(worst, std::abs(q[2] - surface_z(q[0])));
    if (i > 0) largest_step = std::max(largest_step, std::abs(q[2] - last_z));
    last_z = q[2];
  }
  std::printf("two planes: fan worst |z - z(x)| %.3g, largest step between rays %.3g\n", worst,
              largest_step);
  EXPECT_EQ(misses, 0);
  EXPECT_LT(worst, 1e-9);
  EXPECT_LT(largest_step, 1e-5);  // 4e-5 of x per ray, slope <= 0.06
  // Rays along the band at every height between the planes: each finds its x.
  int along_misses = 0;
  double along_worst = 0;
  for (int i = 1; i < 2000; ++i) {
    const double z = 0.5 + 0.02 * i / 2000;
    const Ray ray{{0.6, 0.3, z}, {1, 0, 0}};
    const auto hit = nearest_hit(set, ray);
    if (!hit) {
      ++along_misses;
      continue;
    }
    along_worst = std::max(along_worst, std::abs(surface_z(0.6 + hit->t) - z));
  }
  EXPECT_EQ(along_misses, 0);
  EXPECT_LT(along_worst, 1e-9);
  // The midpoint of the band is the seam: z = 0.51 is reached at x = 1.
  const auto mid = nearest_hit(set, Ray{{0.6, 0.3, 0.51}, {1, 0, 0}});
  ASSERT_TRUE(mid);
  EXPECT_NEAR(0.6 + mid->t, 1.0, 1e-9);
}

// ---------------------------------------------------------------------------------------------
// Regions: the boxes between weight planes that the tracers search.

// The regions of a cell lie in its box with disjoint insides, and hold every zero of f in it:
// along random segments inside one cell, each sign change of f (sampled finely, then bisected)
// lies in one of the cell's regions. The boxes left out are those where f keeps one sign.
TEST(BlendRegions, PartitionTheCellsAndHoldEveryZero) {
  const auto set = CellSet::cut(test::jittered_sphere_model(6, 0.01));
  const core::Blend& blend = *set->blend();
  int overlaps = 0, outside = 0;
  for (std::uint32_t k = 0; k < set->size(); ++k) {
    const Box3& box = set->cells()[k].surface.box;
    const auto [first, last] = blend.region_range(k);
    for (std::uint32_t i = first; i < last; ++i) {
      const Box3& a = blend.region(i).box;
      EXPECT_EQ(blend.region(i).cell, k);
      outside += !box.contains(a);
      for (std::uint32_t j = i + 1; j < last; ++j) {
        const Box3& b = blend.region(j).box;
        bool meet = true;
        for (int ax = 0; ax < 3; ++ax) meet &= a.lo[ax] < b.hi[ax] && b.lo[ax] < a.hi[ax];
        overlaps += meet;
      }
    }
  }
  EXPECT_EQ(outside, 0);
  EXPECT_EQ(overlaps, 0);

  std::mt19937_64 rng(31);
  int zeros = 0, uncovered = 0;
  for (int n = 0; n < 8000; ++n) {
    const CellSegment seg = random_cell_segment(*set, rng);
    const std::uint32_t k = seg.cell;
    for (const double s : sign_changes(*set, seg, 64)) {
      const Vec3 zero = seg.at(s);
      ++zeros;
      bool covered = false;
      const auto [first, last] = blend.region_range(k);
      for (std::uint32_t i = first; i < last && !covered; ++i)
        covered = blend.region(i).box.grown(1e-9).contains(zero);
      uncovered += !covered;
    }
  }
  std::printf("%zu regions for %zu cells; %d zeros of f on segments, %d outside every region\n",
              blend.regions().size(), set->size(), zeros, uncovered);
  EXPECT_GT(zeros, 500);
  EXPECT_EQ(uncovered, 0);
}

// A surface lying on a plane between two regions (the cube's faces lie on weight planes of its
// cells): rays crossing it there get the root from both regions' searches at their own bits,
// and the one the crossing belongs to keeps it. Exactly one region reports each crossing, so a
// tracer trying the regions in any order returns the same hit.
TEST(BlendRegions, ARootOnASharedFaceBelongsToOneRegion) {
  const auto set = CellSet::cut(test::cube_model(7, 0.3));
  const core::Blend& blend = *set->blend();
  // The cube's face x = 0.8 lies on region faces: the test is about those roots.
  int on_plane = 0;
  for (const core::Blend::Region& r : blend.regions()) on_plane += r.box.hi[0] == 0.8;
  ASSERT_GT(on_plane, 0);
  std::mt19937_64 rng(41);
  int rays = 0, duplicates = 0, misses = 0;
  for (int n = 0; n < 3000; ++n) {
    // From outside the cube's +x face toward a point of it, away from its edges.
    const Vec3 target{0.8, uniform(rng, 0.25, 0.75), uniform(rng, 0.25, 0.75)};
    const Vec3 o =
        target + Vec3{uniform(rng, 0.05, 0.15), uniform(rng, -0.1, 0.1), uniform(rng, -0.1, 0.1)};
    const Vec3 d = (target - o).normalized();
    const core::LaneRay<double> r{o[0], o[1], o[2], d[0], d[1], d[2], 0, kInf};
    const double t_face = (target - o).norm();
    int reported = 0;
    for (std::uint32_t i = 0; i < blend.regions().size(); ++i) {
      core::LaneHit<double> h;
      if (set->intersect_region(i, r, h) && std::abs(h.t - t_face) < 1e-9) ++reported;
    }
    ++rays;
    misses += reported == 0;
    duplicates += reported > 1;
  }
  EXPECT_EQ(misses, 0) << "of " << rays;
  EXPECT_EQ(duplicates, 0) << "of " << rays;
}

}  // namespace
}  // namespace quadrics
