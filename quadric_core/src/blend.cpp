#include "quadric_core/blend.hpp"

#include "quadric_core/box_grid.hpp"
#include "quadric_core/box_sign.hpp"
#include "quadric_core/face_contacts.hpp"
#include "quadric_core/quadratic.hpp"
#include "util/parallel_runs.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

namespace quadrics::core {
namespace {

constexpr int kMaxDegree = 11;  // quadric (2) times a cubic ramp on each of three axes
// Cells weighing on one region (a 64-bit mask; a handful on real models).
constexpr int kMaxCandidates = 64;
constexpr int kSubdivisionDepth = 12;  // de Casteljau halvings before a bracket is taken as is
constexpr int kNewtonSteps = 40;
constexpr int kBisectionSteps = 80;
constexpr double kRootWidth = 1e-15;  // of a piece: where the Newton steps stop
// Where they stop too: |g| within this fraction of the sum of its coefficients' magnitudes (a
// few roundings of its value on [0, 1]). Closer in, g's sign is rounding: the steps used to
// halve the bracket there down to kRootWidth, 14.7 values a root on the bunny render, now 3.3.
constexpr double kValueNoise = 1e-15;

// A polynomial in the piece parameter s in [0, 1], power basis, degree `n`.
struct Poly {
  double a[kMaxDegree + 1];
  int n;  // no initializer: arrays of these live on the hot path's stack
};

// p times the cubic q, in place. p's coefficients beyond its degree must be zero and its degree
// at most kMaxDegree - 3 (they stay zero beyond the new degree).
void multiply_by_cubic(Poly& p, const double q[4]) {
  // The terms beyond p's degree are exact zeros: summed in the same ascending order, they leave
  // every sum's bits as the sum over the non-zero terms alone.
  for (int k = p.n + 3; k >= 3; --k)
    p.a[k] = ((0.0 + q[0] * p.a[k]) + q[1] * p.a[k - 1]) + q[2] * p.a[k - 2] + q[3] * p.a[k - 3];
  p.a[2] = ((0.0 + q[0] * p.a[2]) + q[1] * p.a[1]) + q[2] * p.a[0];
  p.a[1] = (0.0 + q[0] * p.a[1]) + q[1] * p.a[0];
  p.a[0] = 0.0 + q[0] * p.a[0];
  p.n += 3;
}

double horner(const Poly& p, double s) {
  double v = p.a[p.n];
  for (int k = p.n - 1; k >= 0; --k) v = v * s + p.a[k];
  return v;
}

// p(s) by Estrin's scheme over all kMaxDegree + 1 coefficients (those beyond the degree are
// zeros): the Newton steps wait on each value, and Horner's chain of eleven dependent
// multiply-adds is three times as long.
double estrin(const double* a, double s) {
  const double s2 = s * s, s4 = s2 * s2, s8 = s4 * s4;
  const double q0 = (a[0] + a[1] * s) + (a[2] + a[3] * s) * s2;
  const double q1 = (a[4] + a[5] * s) + (a[6] + a[7] * s) * s2;
  const double q2 = (a[8] + a[9] * s) + (a[10] + a[11] * s) * s2;
  return (q0 + q1 * s4) + q2 * s8;
}
static_assert(kMaxDegree == 11, "estrin is written out for twelve coefficients");

// C(k, i) / C(n, i) for 0 <= i <= k <= n <= kMaxDegree: the power-to-Bernstein weights.
struct BernsteinTable {
  double w[kMaxDegree + 1][kMaxDegree + 1][kMaxDegree + 1];
  constexpr BernsteinTable() : w{} {
    for (int n = 0; n <= kMaxDegree; ++n)
      for (int k = 0; k <= n; ++k) {
        double ratio = 1;
        for (int i = 0; i <= k; ++i) {
          w[n][k][i] = ratio;
          if (i < k) ratio *= double(k - i) / double(n - i);
        }
      }
  }
};
constexpr BernsteinTable kBernstein;

// Bernstein coefficients on [0, 1] of the power-basis polynomial:
// b_k = sum_{i <= k} C(k, i) / C(n, i) a_i.
void to_bernstein(const Poly& p, double* b) {
  const auto& w = kBernstein.w[p.n];
  for (int k = 0; k <= p.n; ++k) {
    double sum = 0;
    for (int i = 0; i <= k; ++i) sum += w[k][i] * p.a[i];
    b[k] = sum;
  }
}

using detail::axis_ramp;
using detail::scaled_gradient;
using detail::scaled_value;

bool is_filler(const ClippedQuadric& q) { return q.kind == CellKind::Filler; }

// G and grad G at p from one local point: F = x.(A x + b) + (b.x + j) shares A x + b with the
// gradient 2 (A x + b). A feature cell's: its combined value, its active sheet's gradient.
void scaled_value_and_gradient(const ClippedQuadric& q, const Vec3& p, double& value,
                               Vec3& gradient) {
  const Vec3 x = q.frame.to_local(p);
  if (q.has_sheets()) {
    value = q.eval_local(x) / q.frame.inv_scale;
    gradient = q.local_gradient(x);
    return;
  }
  const auto& c = q.quadric.c;
  const double hx = c[0] * x[0] + c[1] * x[1] + c[2] * x[2] + c[3];
  const double hy = c[1] * x[0] + c[4] * x[1] + c[5] * x[2] + c[6];
  const double hz = c[2] * x[0] + c[5] * x[1] + c[7] * x[2] + c[8];
  gradient = {2 * hx, 2 * hy, 2 * hz};
  const double f =
      (x[0] * hx + x[1] * hy + x[2] * hz) + (c[3] * x[0] + c[6] * x[1] + c[8] * x[2] + c[9]);
  value = f / q.frame.inv_scale;
}

// Whether the quadratic's Bernstein coefficients are all >= tau (sign +1), all <= -tau (-1),
// or neither (0): then the quadratic cannot vanish on [0, 1] in the first two cases.
// The quadratic's Bernstein coefficients on [0, 1].
std::array<double, 3> quadratic_bernstein(const Poly& q) {
  return {q.a[0], q.a[0] + 0.5 * q.a[1], q.a[0] + q.a[1] + q.a[2]};
}

int strict_sign(const Poly& q, double tau) {
  const auto [b0, b1, b2] = quadratic_bernstein(q);
  if (b0 >= tau && b1 >= tau && b2 >= tau) return 1;
  if (b0 <= -tau && b1 <= -tau && b2 <= -tau) return -1;
  return 0;
}

// Where the control polygon of Bernstein coefficients b[0..n] on [lo, hi] first crosses zero
// (between the last non-zero coefficient of b[0]'s sign and the next one of the other): close
// to the root of a polynomial with one sign change, the Newton steps' start.
double polygon_crossing(const double* b, int n, double lo, double hi) {
  int last = 0;
  for (int k = 1; k <= n; ++k) {
    if (b[k] == 0) continue;
    if ((b[k] > 0) != (b[last] > 0)) {
      const double at = last + (k - last) * (b[last] / (b[last] - b[k]));
      return lo + (hi - lo) * (at / n);
    }
    last = k;
  }
  return 0.5 * (lo + hi);
}

// The first s in [0, 1] where p vanishes, from its Bernstein coefficients: sub-intervals whose
// coefficients have one sign are dropped (convex hull), one with a single sign change holds
// exactly one root, which Newton steps on the polynomial find. Front to back, fixed depth.
bool first_root(const Poly& p, double& root) {
  struct Node {
    double b[kMaxDegree + 1];
    double lo, hi;
    int depth;
  };
  Node stack[kSubdivisionDepth + 2];
  int size = 1;
  to_bernstein(p, stack[0].b);
  stack[0].lo = 0, stack[0].hi = 1, stack[0].depth = 0;
  const int n = p.n;
  while (size > 0) {
    const Node node = stack[--size];
    const double* b = node.b;
    if (b[0] == 0) {
      root = node.lo;
      return true;
    }
    int changes = 0;
    double last = b[0];
    for (int k = 1; k <= n; ++k) {
      if (b[k] == 0) continue;
      if ((b[k] > 0) != (last > 0)) ++changes;
      last = b[k];
    }
    if (changes == 0) continue;
    const bool bracket = b[n] != 0 && ((b[0] > 0) != (b[n] > 0));
    if (changes == 1 || node.depth == kSubdivisionDepth) {
      if (!bracket) continue;  // a touching pair of roots closer than 2^-depth, or noise
      // Newton steps from the control polygon's crossing (3.3 values a root on the bunny
      // render, 3.7 from the secant of the bracket's ends), kept inside the bracket (which
      // every value narrows; a step leaving it is a halving), until |p| is rounding.
      double a = node.lo, c = node.hi, fc = b[n];
      double x = polygon_crossing(b, n, a, c);
      if (!(x > a && x < c)) x = 0.5 * (a + c);
      double slope[kMaxDegree + 1] = {};  // p' (zeros beyond its degree)
      double size = std::abs(p.a[0]);
      for (int k = 1; k <= n; ++k) slope[k - 1] = k * p.a[k], size += std::abs(p.a[k]);
      const double noise = kValueNoise * size;
      for (int i = 0; i < kNewtonSteps; ++i) {
        const double fx = estrin(p.a, x), dfx = estrin(slope, x);
        if (std::abs(fx) <= noise) break;
        if ((fx > 0) == (fc > 0))
          c = x, fc = fx;
        else
          a = x;
        double next = x - fx / dfx;
        if (!(next > a && next < c)) next = 0.5 * (a + c);
        const bool converged = std::abs(next - x) <= kRootWidth || c - a <= kRootWidth;
        x = next;
        if (converged) break;
      }
      root = x;
      return true;
    }
    // Halve by de Casteljau: the left half's coefficients are the first column of the
    // triangle, the right half's the last diagonal.
    Node left, right;
    double tri[kMaxDegree + 1];
    std::copy(b, b + n + 1, tri);
    for (int r = 0; r <= n; ++r) {
      left.b[r] = tri[0];
      right.b[n - r] = tri[n - r];
      for (int k = 0; k < n - r; ++k) tri[k] = 0.5 * (tri[k] + tri[k + 1]);
    }
    const double mid = 0.5 * (node.lo + node.hi);
    left.lo = node.lo, left.hi = mid, right.lo = mid, right.hi = node.hi;
    left.depth = right.depth = node.depth + 1;
    stack[size++] = right;
    stack[size++] = left;
  }
  return false;
}

// Whether g keeps one sign at both ends of its piece with a margin far above the rounding of
// its terms (whose coefficients' magnitudes sum to `magnitude`): f's own values there, summed
// from the points (Blend::value), then have that sign too, and need not be computed.
bool decisive_ends(const Poly& g, double magnitude) {
  const double tol = 1e-9 * magnitude;
  const double g0 = g.a[0], g1 = horner(g, 1.0);
  return (g0 > tol && g1 > tol) || (g0 < -tol && g1 < -tol);
}

// Cells whose weight may be non-zero on a span of one ray in one cell, ascending, with the
// part [a, b] of the span inside each one's grown box.
struct Candidate {
  std::uint32_t cell;
  // The cell's F at t = t0 + x (t0: the span's start): f[0] + f[1] x + f[2] x^2, per sheet (a
  // feature cell's F is the combination of its sheets', cell.combine).
  double f[kMaxSheets][3];
};

// The blended sums over `ids` (ascending) at p.
struct Sums {
  int count = 0;
  std::uint32_t only = 0;
  double numerator = 0, denominator = 0;
  Vec3 d_numerator = Vec3::Zero(), d_denominator = Vec3::Zero();
};

// The x where two sheets' quadratics along a ray (f[0] + f[1] x + f[2] x^2) are equal, as
// real roots of their difference (at most two, ascending; none when it is identically zero).
int sheet_crossings(const double* f, const double* g, double x[2]) {
  return quadratic_roots(f[0] - g[0], f[1] - g[1], f[2] - g[2], x);
}

}  // namespace

Blend::Blend(std::span<const LeafCell> cells, double margin_fraction)
    : grown_(cells.size()),
      inner_(cells.size()),
      core_(cells.size()),
      inverse_widths_(cells.size()),
      root_faces_(cells.size(), 0),
      margin_fraction_(margin_fraction),
      first_(cells.size() + 1, 0) {
  if (!(margin_fraction > 0 && margin_fraction < 0.5))
    throw std::invalid_argument("blend margin must be a fraction in (0, 0.5), got " +
                                std::to_string(margin_fraction));
  const std::size_t n = cells.size();
  auto box = [&](std::size_t i) -> const Box3& { return cells[i].surface.box; };
  // margin[i][a][side]: side 0 the lo face, 1 the hi face.
  std::vector<std::array<std::array<double, 2>, 3>> margin(n);
  for (std::size_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a)
      margin[i][a] = {margin_fraction * box(i).extent(a), margin_fraction * box(i).extent(a)};
  // lo_cell's hi face is hi_cell's lo face. A filler narrows only fillers' margins: the fitted
  // cells blend among themselves as if the empty leaves were not there.
  for_each_face_contact(n, box, [&](std::uint32_t lo_cell, std::uint32_t hi_cell, int a) {
    const bool lo_filler = is_filler(cells[lo_cell].surface);
    const bool hi_filler = is_filler(cells[hi_cell].surface);
    if (lo_filler || !hi_filler)
      margin[lo_cell][a][1] =
          std::min(margin[lo_cell][a][1], margin_fraction * box(hi_cell).extent(a));
    if (hi_filler || !lo_filler)
      margin[hi_cell][a][0] =
          std::min(margin[hi_cell][a][0], margin_fraction * box(lo_cell).extent(a));
  });
  Box3 root;
  for (std::size_t i = 0; i < n; ++i) root.extend(box(i));
  for (std::size_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) {
      if (box(i).lo[a] <= root.lo[a]) root_faces_[i] |= std::uint8_t(1u << (2 * a));
      if (box(i).hi[a] >= root.hi[a]) root_faces_[i] |= std::uint8_t(1u << (2 * a + 1));
    }
  for (std::size_t i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) {
      grown_[i].lo[a] = box(i).lo[a] - margin[i][a][0];
      grown_[i].hi[a] = box(i).hi[a] + margin[i][a][1];
      inner_[i].lo[a] = box(i).lo[a] + margin[i][a][0];
      inner_[i].hi[a] = box(i).hi[a] - margin[i][a][1];
      inverse_widths_[i].lo[a] = 1 / (inner_[i].lo[a] - grown_[i].lo[a]);
      inverse_widths_[i].hi[a] = 1 / (grown_[i].hi[a] - inner_[i].hi[a]);
    }
  }
  // Neighbours: j weighs on k's points when j's grown box meets k's box (open).
  auto weighs_on = [&](std::uint32_t j, std::uint32_t k) {
    for (int a = 0; a < 3; ++a)
      if (!(grown_[j].lo[a] < box(k).hi[a] && grown_[j].hi[a] > box(k).lo[a])) return false;
    return true;
  };
  std::vector<std::vector<std::uint32_t>> lists(n);
  {
    const BoxGrid grown_grid(n, [&](std::size_t i) -> const Box3& { return grown_[i]; });
    std::vector<std::uint32_t> seen;
    for (std::size_t k = 0; k < n; ++k)
      grown_grid.for_each_candidate(box(k), seen, std::uint32_t(k + 1), [&](std::uint32_t j) {
        if (j != k && weighs_on(j, std::uint32_t(k))) lists[k].push_back(j);
      });
  }
  for (std::size_t k = 0; k < n; ++k) {
    std::sort(lists[k].begin(), lists[k].end());  // a fixed summation order
    first_[k + 1] = first_[k] + std::uint32_t(lists[k].size());
    // The core: k's box with each neighbour's grown box cut off along the axis where that
    // costs the least (a neighbour lies beyond k's box along at least one axis).
    Box3 core = box(k);
    for (const std::uint32_t j : lists[k]) {
      int best_axis = -1, best_side = 0;
      double best_cost = std::numeric_limits<double>::infinity();
      for (int a = 0; a < 3; ++a) {
        const double extent = std::max(box(k).extent(a), 1e-300);
        if (box(j).lo[a] >= box(k).hi[a]) {
          const double cost = (core.hi[a] - std::min(core.hi[a], grown_[j].lo[a])) / extent;
          if (cost < best_cost) best_cost = cost, best_axis = a, best_side = 1;
        }
        if (box(j).hi[a] <= box(k).lo[a]) {
          const double cost = (std::max(core.lo[a], grown_[j].hi[a]) - core.lo[a]) / extent;
          if (cost < best_cost) best_cost = cost, best_axis = a, best_side = 0;
        }
      }
      if (best_axis < 0) {
        core = Box3{};  // overlapping cells: no core
        break;
      }
      if (best_side == 1)
        core.hi[best_axis] = std::min(core.hi[best_axis], grown_[j].lo[best_axis]);
      else
        core.lo[best_axis] = std::max(core.lo[best_axis], grown_[j].hi[best_axis]);
    }
    core_[k] = core;
  }
  ids_.reserve(first_[n]);
  for (const auto& l : lists) ids_.insert(ids_.end(), l.begin(), l.end());
  build_regions(cells);
}

std::span<const std::uint32_t> Blend::neighbors(std::uint32_t k) const {
  return std::span<const std::uint32_t>(ids_).subspan(first_[k], first_[k + 1] - first_[k]);
}

std::size_t Blend::memory_bytes() const {
  return (grown_.capacity() + inner_.capacity() + core_.capacity() + inverse_widths_.capacity()) *
             sizeof(Box3) +
         (first_.capacity() + ids_.capacity() + region_first_.capacity() +
          region_cells_.capacity()) *
             sizeof(std::uint32_t) +
         regions_.capacity() * sizeof(Region);
}

namespace {

// Visits k and its neighbours in ascending index order.
template <class Fn>
void for_each_cell(std::span<const std::uint32_t> neighbors, std::uint32_t k, Fn fn) {
  bool own_done = false;
  for (const std::uint32_t j : neighbors) {
    if (!own_done && j > k) fn(k), own_done = true;
    fn(j);
  }
  if (!own_done) fn(k);
}

}  // namespace

void Blend::build_regions(std::span<const LeafCell> cells) {
  const std::size_t n = grown_.size();
  // Cells in chunks of a fixed size, each chunk's regions built apart (on any thread) and
  // joined in order: the same regions for any thread count.
  constexpr std::size_t kChunk = 32;
  const std::size_t chunks = (n + kChunk - 1) / kChunk;
  std::vector<RegionBuffer> buffers(chunks);
  std::vector<std::uint32_t> counts(n, 0);
  util::parallel_runs(chunks, 1, [&](std::size_t c) {
    RegionScratch scratch;
    for (std::size_t k = c * kChunk; k < std::min(n, (c + 1) * kChunk); ++k) {
      const std::size_t before = buffers[c].regions.size();
      cell_regions(cells, std::uint32_t(k), scratch, buffers[c]);
      counts[k] = std::uint32_t(buffers[c].regions.size() - before);
    }
  });
  region_first_.assign(n + 1, 0);
  for (std::size_t k = 0; k < n; ++k) region_first_[k + 1] = region_first_[k] + counts[k];
  regions_.clear();
  regions_.reserve(region_first_[n]);
  std::size_t weighers = 0;
  for (const RegionBuffer& b : buffers) weighers += b.cells.size();
  region_cells_.clear();
  region_cells_.reserve(weighers);
  for (const RegionBuffer& b : buffers) {
    const std::uint32_t offset = std::uint32_t(region_cells_.size());
    for (Region r : b.regions) {
      r.first += offset;
      regions_.push_back(r);
    }
    region_cells_.insert(region_cells_.end(), b.cells.begin(), b.cells.end());
  }
}

void Blend::cell_regions(std::span<const LeafCell> cells, std::uint32_t k, RegionScratch& s,
                         RegionBuffer& out) const {
  s.local.clear();
  for_each_cell(neighbors(k), k, [&](std::uint32_t j) { s.local.push_back(j); });
  const std::vector<std::uint32_t>& local = s.local;
  const std::size_t words = (local.size() + 63) / 64;
  const Box3& box = cells[k].surface.box;
  // Per local cell, its strict sign on the part of k's box it weighs on (0: may vanish there):
  // every region inherits it, so only the undecided ones are bounded again per region.
  s.local_sign.assign(local.size(), 0);
  for (std::size_t l = 0; l < local.size(); ++l) {
    Box3 part;
    for (int a = 0; a < 3; ++a) {
      part.lo[a] = std::max(box.lo[a], grown_[local[l]].lo[a]);
      part.hi[a] = std::min(box.hi[a], grown_[local[l]].hi[a]);
    }
    s.local_sign[l] = std::int8_t(strict_sign_on_box(cells[local[l]].surface, part.lo, part.hi));
  }
  // Per axis the planes inside k's box, and cover[a][slab]: bit l (in 64-bit words) when
  // local[l]'s grown box covers the slab's inside.
  for (int a = 0; a < 3; ++a) {
    std::vector<double>& c = s.coords[a];
    c.assign({box.lo[a], box.hi[a]});
    for (const std::uint32_t j : local)
      for (const double plane : weight_planes(j, a))
        if (plane > box.lo[a] && plane < box.hi[a]) c.push_back(plane);
    std::sort(c.begin(), c.end());
    c.erase(std::unique(c.begin(), c.end()), c.end());
    const std::size_t slabs = c.size() - 1;
    s.cover[a].assign(slabs * words, 0);
    for (std::size_t slab = 0; slab < slabs; ++slab) {
      const double mid = 0.5 * c[slab] + 0.5 * c[slab + 1];
      for (std::size_t l = 0; l < local.size(); ++l)
        if (grown_[local[l]].lo[a] < mid && mid < grown_[local[l]].hi[a])
          s.cover[a][slab * words + l / 64] |= std::uint64_t(1) << (l % 64);
    }
  }
  const Box3& core = core_[k];
  const bool has_core = !core.is_empty() && core.smallest_extent() > 0;
  // The boxes of the planes' grid, each with the cells whose grown box covers it. Along z, a
  // run of boxes with the same weighers is one region where no weigher's plane lies between
  // them (the planes there are other cells': no weight changes form).
  const std::vector<double>& zs = s.coords[2];
  auto weighers_at = [&](std::size_t i, std::size_t j, std::size_t l, std::uint64_t* bits) {
    for (std::size_t w = 0; w < words; ++w)
      bits[w] = s.cover[0][i * words + w] & s.cover[1][j * words + w] & s.cover[2][l * words + w];
  };
  auto in_core = [&](const Box3& r) { return has_core && core.contains(r); };
  s.run.resize(2 * words);
  std::uint64_t* bits = s.run.data();
  std::uint64_t* next = bits + words;
  for (std::size_t i = 0; i + 1 < s.coords[0].size(); ++i)
    for (std::size_t j = 0; j + 1 < s.coords[1].size(); ++j)
      for (std::size_t l = 0; l + 1 < zs.size();) {
        Box3 r;
        r.lo[0] = s.coords[0][i], r.hi[0] = s.coords[0][i + 1];
        r.lo[1] = s.coords[1][j], r.hi[1] = s.coords[1][j + 1];
        r.lo[2] = zs[l], r.hi[2] = zs[l + 1];
        if (in_core(r)) {  // the core is one region
          ++l;
          continue;
        }
        weighers_at(i, j, l, bits);
        s.weighers.clear();
        s.signs.clear();
        for (std::size_t w = 0; w < words; ++w)
          for (std::uint64_t m = bits[w]; m != 0; m &= m - 1) {
            const std::size_t at = 64 * w + std::size_t(__builtin_ctzll(m));
            s.weighers.push_back(local[at]);
            s.signs.push_back(s.local_sign[at]);
          }
        std::size_t end = l + 1;  // the run is [l, end)
        for (; end + 1 < zs.size(); ++end) {
          Box3 following = r;
          following.lo[2] = zs[end], following.hi[2] = zs[end + 1];
          if (in_core(following)) break;
          weighers_at(i, j, end, next);
          if (!std::equal(bits, bits + words, next)) break;
          bool plane_of_a_weigher = false;
          for (const std::uint32_t w : s.weighers)
            for (const double plane : weight_planes(w, 2)) plane_of_a_weigher |= plane == zs[end];
          if (plane_of_a_weigher) break;
        }
        r.hi[2] = zs[end];
        add_region(cells, k, r, local, s.weighers, s.signs, out);
        l = end;
      }
  if (has_core) {
    const std::int8_t own_sign =
        s.local_sign[std::size_t(std::find(local.begin(), local.end(), k) - local.begin())];
    add_region(cells, k, core, local, std::span<const std::uint32_t>(&k, 1),
               std::span<const std::int8_t>(&own_sign, 1), out);
  }
}

void Blend::add_region(std::span<const LeafCell> cells, std::uint32_t k, const Box3& box,
                       std::span<const std::uint32_t> local,
                       std::span<const std::uint32_t> weighers,
                       std::span<const std::int8_t> known_signs, RegionBuffer& out) const {
  // Past the 64th (in index order) a weigher is left out: no real model comes near (a point is
  // weighed on by a handful of cells).
  const std::size_t count = std::min<std::size_t>(weighers.size(), kMaxCandidates);
  if (count == 0) return;  // no weight: f is not defined here (not inside a cell's box)
  Region r{box, k, std::uint32_t(out.cells.size()), std::uint32_t(count), 0, 0, 0};
  bool fitted = false;
  for (std::size_t i = 0; i < count; ++i) {
    if (is_filler(cells[weighers[i]].surface))
      r.fillers |= std::uint64_t(1) << i;
    else
      fitted = true;
  }
  const Box3& cell_box = cells[k].surface.box;
  // A fitted cell's own weight reaches beyond every face of its regions: jumps lie in fillers.
  const bool may_jump = fitted && is_filler(cells[k].surface);
  for (int a = 0; a < 3; ++a)
    for (int side = 0; side < 2; ++side) {
      const int bit = 2 * a + side;
      const double face = side ? box.hi[a] : box.lo[a];
      const bool on_cell_face = face == (side ? cell_box.hi[a] : cell_box.lo[a]);
      if (on_cell_face && (root_faces_[k] >> bit) & 1) {
        r.root_faces |= std::uint8_t(1u << bit);
        continue;  // nothing beyond
      }
      if (!may_jump) continue;
      // Whether a fitted cell weighs just beyond the face (over its inside): else f leaves the
      // fitted cells' blend there for the fillers' sign.
      bool beyond = false;
      for (const std::uint32_t j : local) {
        if (is_filler(cells[j].surface)) continue;
        const Box3& g = grown_[j];
        bool meets =
            side ? (g.lo[a] <= face && face < g.hi[a]) : (g.lo[a] < face && face <= g.hi[a]);
        for (int b = 0; b < 3 && meets; ++b) {
          if (b == a) continue;
          const double mid = 0.5 * box.lo[b] + 0.5 * box.hi[b];
          meets = g.lo[b] < mid && mid < g.hi[b];
        }
        if (meets) {
          beyond = true;
          break;
        }
      }
      if (!beyond) r.jump_faces |= std::uint8_t(1u << bit);
    }
  // The weighers' value ranges on the box (value_range_on_box), each bounded once: a strict
  // sign, when not known, is the range's, and f's bounds are made of the ranges.
  std::array<double, 2> ranges[kMaxCandidates];
  std::uint64_t ranged = 0;
  auto range_of = [&](std::size_t i) -> const std::array<double, 2>& {
    if (!((ranged >> i) & 1)) {
      ranges[i] = value_range_on_box(cells[weighers[i]].surface, box.lo, box.hi);
      ranged |= std::uint64_t(1) << i;
    }
    return ranges[i];
  };
  // The strict sign every fitted cell weighing keeps on the box (0: none, or they may vanish or
  // differ), and the fillers' (fillers are constants).
  auto common_sign = [&](bool of_fillers) {
    int common = 2;
    for (std::size_t i = 0; i < count && common != 0; ++i) {
      if (((r.fillers >> i) & 1) != std::uint64_t(of_fillers)) continue;
      int s = known_signs[i];
      if (s == 0) {
        const auto [low, high] = range_of(i);
        s = low > 0 ? 1 : high < 0 ? -1 : 0;
      }
      common = common == 2 || common == s ? s : 0;
    }
    return common == 2 ? 0 : common;
  };
  // f's strict sign on the box, when the weighers' own signs do not show one: from their
  // weights' and values' ranges (region_sign_on_box).
  int sign = common_sign(!fitted);
  if (sign == 0) {
    for (std::uint64_t m = detail::counting_weighers(count, r.fillers); m != 0; m &= m - 1)
      range_of(std::size_t(__builtin_ctzll(m)));
    sign =
        region_sign_on_box(*this, weighers.first(count), r.fillers,
                           std::span<const std::array<double, 2>>(ranges, count), box.lo, box.hi);
  }
  // f jumps at a jump face from the fitted cells' sign to the fillers': no hit where they agree.
  if (r.jump_faces != 0 && sign != 0 && common_sign(true) == sign) r.jump_faces = 0;
  // Left out when f keeps one strict sign on the box, unless that sign is negative on a root
  // face, or f may jump (caps).
  if (r.jump_faces == 0 && (sign == 1 || (sign == -1 && r.root_faces == 0))) return;
  out.regions.push_back(r);
  out.cells.insert(out.cells.end(), weighers.begin(), weighers.begin() + long(count));
}

// The sums at p over the cells `visit` hands out, ascending; with `derivatives`, their gradients.
template <bool kDerivatives, class Visit>
static Sums blend_sums(const Blend& blend, std::span<const LeafCell> cells, const Vec3& p,
                       Visit visit) {
  // Fitted cells and fillers summed apart: fillers count only where no fitted cell weighs.
  Sums fitted, fillers;
  visit([&](std::uint32_t j) {
    detail::Ramp r[3];
    for (int a = 0; a < 3; ++a) {
      r[a] = axis_ramp(blend.grown_box(j), blend.inner_box(j), blend.inverse_widths(j), a, p[a]);
      if (r[a].value == 0) return;
    }
    const double w = r[0].value * r[1].value * r[2].value;
    const ClippedQuadric& q = cells[j].surface;
    Sums& s = is_filler(q) ? fillers : fitted;
    double g;
    Vec3 dg;
    if constexpr (kDerivatives)
      scaled_value_and_gradient(q, p, g, dg);
    else
      g = scaled_value(q, p);
    ++s.count;
    s.only = j;
    s.numerator += w * g;
    s.denominator += w;
    if constexpr (kDerivatives) {
      const Vec3 dw{r[0].slope * r[1].value * r[2].value, r[0].value * r[1].slope * r[2].value,
                    r[0].value * r[1].value * r[2].slope};
      for (int a = 0; a < 3; ++a) {
        s.d_numerator[a] += dw[a] * g + w * dg[a];
        s.d_denominator[a] += dw[a];
      }
    }
  });
  return fitted.count > 0 ? fitted : fillers;
}

static double numerator_of(std::span<const LeafCell> cells, const Sums& s, const Vec3& p) {
  if (s.count == 0) return std::numeric_limits<double>::quiet_NaN();
  if (s.count == 1) return scaled_value(cells[s.only].surface, p);
  return s.numerator;
}

static Vec3 gradient_of(std::span<const LeafCell> cells, const Sums& s, const Vec3& p) {
  if (s.count == 0) return Vec3::Zero();
  if (s.count == 1) return scaled_gradient(cells[s.only].surface, p);
  const double f = s.numerator / s.denominator;
  Vec3 g;
  for (int a = 0; a < 3; ++a) g[a] = (s.d_numerator[a] - f * s.d_denominator[a]) / s.denominator;
  return g;
}

double Blend::value(std::span<const LeafCell> cells, std::uint32_t k, const Vec3& p) const {
  const Sums s =
      blend_sums<false>(*this, cells, p, [&](auto fn) { for_each_cell(neighbors(k), k, fn); });
  return numerator_of(cells, s, p);
}

Vec3 Blend::gradient(std::span<const LeafCell> cells, std::uint32_t k, const Vec3& p) const {
  const Sums s =
      blend_sums<true>(*this, cells, p, [&](auto fn) { for_each_cell(neighbors(k), k, fn); });
  return gradient_of(cells, s, p);
}

bool Blend::intersect(std::span<const LeafCell> cells, std::uint32_t k, const LaneRay<double>& ray,
                      LaneHit<double>& hit) const {
  // Regions are disjoint boxes: a nearer hit only cuts off the spans of regions behind it.
  LaneRay<double> r = ray;
  bool found = false;
  for (std::uint32_t i = region_first_[k]; i < region_first_[k + 1]; ++i) {
    LaneHit<double> h;
    if (!intersect_region(cells, i, r, h)) continue;
    if (found && !(h.t < hit.t)) continue;
    hit = h, found = true, r.tfar = h.t;
  }
  return found;
}

bool Blend::intersect_region(std::span<const LeafCell> cells, std::uint32_t region,
                             const LaneRay<double>& r, LaneHit<double>& hit) const {
  double t0, t1;
  if (!region_may_hit(*this, cells.data(), region, r, true, t0, t1)) return false;
  return search_region(cells, regions_[region], r, t0, t1, hit);
}

bool Blend::intersect_region_tested(std::span<const LeafCell> cells, std::uint32_t region,
                                    const LaneRay<double>& r, LaneHit<double>& hit) const {
  // The span region_may_hit clipped (the same arithmetic), which it found not empty.
  const double inv[3] = {detail::inverse_direction(r.dx), detail::inverse_direction(r.dy),
                         detail::inverse_direction(r.dz)};
  double t0 = r.tnear, t1 = r.tfar;
  detail::clip_box_inv(r, inv, regions_[region].box, t0, t1);
  return search_region(cells, regions_[region], r, t0, t1, hit);
}

bool Blend::search_region(std::span<const LeafCell> cells, const Region& region,
                          const LaneRay<double>& r, double t0, double t1,
                          LaneHit<double>& hit) const {
  const std::uint32_t k = region.cell;
  const Box3& box = cells[k].surface.box;
  const double dir[3] = {r.dx, r.dy, r.dz}, org[3] = {r.ox, r.oy, r.oz};
  const double inv[3] = {detail::inverse_direction(r.dx), detail::inverse_direction(r.dy),
                         detail::inverse_direction(r.dz)};
  // The cells weighing on the region (ascending); those that count (the fitted ones, or the
  // fillers where none is fitted) with their F along the ray as a quadratic in t - t0. Along an
  // axis the ray is parallel to, a cell weighs only strictly inside its grown box: a ray on the
  // region's face may lie on a weigher's grown face.
  Candidate cand[kMaxCandidates];
  int count = 0;
  std::uint64_t filler_mask = 0, feature_mask = 0;  // bit c: cand[c] is a filler / has sheets
  const std::uint32_t* ids = region_cells_.data() + region.first;
  for (std::uint32_t i = 0; i < region.count; ++i) {
    const std::uint32_t j = ids[i];
    bool weighs = true;
    for (int axis = 0; axis < 3; ++axis)
      if (dir[axis] == 0 && !(org[axis] > grown_[j].lo[axis] && org[axis] < grown_[j].hi[axis]))
        weighs = false;
    if (!weighs) continue;
    Candidate& c = cand[count++];
    c.cell = j;
    const ClippedQuadric& q = cells[j].surface;
    if (is_filler(q)) filler_mask |= std::uint64_t(1) << (count - 1);
    if (q.has_sheets()) feature_mask |= std::uint64_t(1) << (count - 1);
  }
  if (count == 0) return false;
  // Fillers weigh only where no fitted cell does (blend_sums).
  const std::uint64_t active = detail::counting_weighers(std::size_t(count), filler_mask);
  for (std::uint64_t m = active; m != 0; m &= m - 1) {
    Candidate& c = cand[__builtin_ctzll(m)];
    const ClippedQuadric& q = cells[c.cell].surface;
    for (int sheet = 0; sheet < q.sheet_count; ++sheet)
      detail::ray_quadratic(q, r, t0, 1.0, c.f[sheet][0], c.f[sheet][1], c.f[sheet][2], sheet);
  }

  auto point = [&](double t) { return Vec3{r.ox + t * r.dx, r.oy + t * r.dy, r.oz + t * r.dz}; };
  auto visit = [&](auto fn) {
    for (int c = 0; c < count; ++c) fn(cand[c].cell);
  };
  auto canonical = [&](double t) {
    const Vec3 p = point(t);
    return numerator_of(cells, blend_sums<false>(*this, cells, p, visit), p);
  };
  // The sheet of a candidate's F active at t (0 on a single-sheet cell).
  auto active_sheet_on = [&](const Candidate& c, double t) {
    const ClippedQuadric& q = cells[c.cell].surface;
    if (!q.has_sheets()) return 0;
    const double x = t - t0;
    double v[kMaxSheets] = {};
    for (int s = 0; s < q.sheet_count; ++s) v[s] = c.f[s][0] + x * (c.f[s][1] + x * c.f[s][2]);
    return q.active_of(v);
  };

  // The pieces: the span, cut where two sheets of a feature cell cross (F switches from one to
  // the other there). No weight changes form inside a region.
  constexpr int kMaxBreaks = 2 + 2 * kMaxCandidates;
  double breaks[kMaxBreaks];
  int break_count = 0;
  breaks[break_count++] = t0;
  for (std::uint64_t m = feature_mask & active; m != 0; m &= m - 1) {
    const int c = __builtin_ctzll(m);
    const ClippedQuadric& q = cells[cand[c].cell].surface;
    for (int i = 0; i < q.sheet_count; ++i)
      for (int j = i + 1; j < q.sheet_count; ++j) {
        double x[2];
        const int n = sheet_crossings(cand[c].f[i], cand[c].f[j], x);
        for (int e = 0; e < n; ++e) {
          const double tp = t0 + x[e];
          if (!(tp > t0 && tp < t1) || break_count == kMaxBreaks - 1) continue;
          int at = break_count;
          while (breaks[at - 1] > tp) --at;  // breaks[0] = t0 < tp
          if (breaks[at - 1] == tp) continue;
          for (int b = break_count; b > at; --b) breaks[b] = breaks[b - 1];
          breaks[at] = tp;
          ++break_count;
        }
      }
  }
  breaks[break_count++] = t1;

  // What g is on the piece [ta, tb]: kNoRoot when it cannot vanish there (every cell weighing
  // on it keeps one strict sign on it), kOneCell when one cell alone weighs on it (f is that
  // cell's quadric: `only`), else kBlend with g as a polynomial in s.
  enum Piece { kNoRoot, kOneCell, kBlend, kBlendBounded };
  const Vec3 center{0.5 * region.box.lo[0] + 0.5 * region.box.hi[0],
                    0.5 * region.box.lo[1] + 0.5 * region.box.hi[1],
                    0.5 * region.box.lo[2] + 0.5 * region.box.hi[2]};
  auto piece_polynomial = [&](double ta, double tb, Poly& g, std::uint32_t& only, int& sign_out,
                              double& magnitude) {
    const double h = tb - ta;
    int idx[kMaxCandidates];
    Poly quadratic[kMaxCandidates];
    int n_active = 0, common_sign = 0;
    bool mixed = false;
    for (std::uint64_t m = active; m != 0; m &= m - 1) {
      const int c = __builtin_ctzll(m);
      // F on the piece in s: the candidate's quadratic in t - t0, moved to ta and scaled by h
      // (a feature cell's: the sheet active at the piece's middle, which is F on the whole
      // piece when other cells weigh on it too: such pieces end at every crossing).
      const double u = ta - t0;
      auto on_piece = [&](const double* f, Poly& q) {
        q.n = 2;
        q.a[0] = f[0] + u * (f[1] + u * f[2]);
        q.a[1] = h * (f[1] + 2 * u * f[2]);
        q.a[2] = h * h * f[2];
      };
      Poly& q = quadratic[n_active];
      on_piece(cand[c].f[active_sheet_on(cand[c], 0.5 * ta + 0.5 * tb)], q);
      int sign = strict_sign(q, detail::kBlendSignTolerance);
      const ClippedQuadric& cell = cells[cand[c].cell].surface;
      if (cell.has_sheets()) {
        // F's sign on the piece: its sheets' strict signs combined as F combines them.
        int signs[kMaxSheets] = {};
        for (int s = 0; s < cell.sheet_count; ++s) {
          Poly sheet;
          on_piece(cand[c].f[s], sheet);
          signs[s] = strict_sign(sheet, detail::kBlendSignTolerance);
        }
        sign = cell.combine(signs);
      }
      if (sign == 0 || (n_active > 0 && sign != common_sign)) mixed = true;
      common_sign = sign;
      idx[n_active++] = c;
    }
    sign_out = common_sign;
    if (!mixed) return kNoRoot;
    if (n_active == 1) {
      only = cand[idx[0]].cell;
      return kOneCell;
    }
    const Vec3 pa = point(ta);
    // Cell j's weight on axis a along the piece: false where it is 1, else smoothstep(u0 + du s).
    auto ramp_on_piece = [&](std::uint32_t j, int a, double& u0, double& du) {
      const detail::RegionRamp ramp = detail::region_ramp(*this, j, a, center[a]);
      if (!ramp.ramps) return false;
      u0 = (pa[a] - ramp.from) * ramp.scale;
      du = h * dir[a] * ramp.scale;
      return true;
    };
    // Bounds of g on the piece: each term's weight range (detail::weight_range) times its
    // quadratic's Bernstein bounds. When they keep g of one sign far beyond the rounding of its
    // terms, the polynomial would show no root and leave the piece as kBlendBounded does; it
    // is not built. A piece that is the whole span has passed the same bounds in
    // region_may_hit.
    if (break_count > 2) {
      detail::TermBounds<double> bounds{0, 0, 0};
      for (int i = 0; i < n_active; ++i) {
        const std::uint32_t j = cand[idx[i]].cell;
        const double scale = 1 / cells[j].surface.frame.inv_scale;
        const auto [b0, b1, b2] = quadratic_bernstein(quadratic[i]);
        const double lo = scale * std::min({b0, b1, b2}), hi = scale * std::max({b0, b1, b2});
        bounds = detail::add_term(
            bounds, detail::weight_range<double>(*this, j, center.data(), org, dir, ta, tb), lo,
            hi);
      }
      if (detail::keeps_positive(bounds) || detail::keeps_negative(bounds)) return kBlendBounded;
    }
    g.n = 0;
    std::fill(g.a, g.a + kMaxDegree + 1, 0.0);
    // The terms' magnitudes summed per degree: one long chain of additions would cost more
    // than the terms themselves.
    double magnitudes[kMaxDegree + 1] = {};
    for (int i = 0; i < n_active; ++i) {
      const std::uint32_t j = cand[idx[i]].cell;
      // The term w_j G_j: G_j (F_j / inv_scale), times the ramp of each axis where j's weight
      // is not 1 on the piece.
      Poly term;
      std::fill(term.a, term.a + kMaxDegree + 1, 0.0);
      term.n = 2;
      const double scale = 1 / cells[j].surface.frame.inv_scale;
      for (int d = 0; d <= 2; ++d) term.a[d] = quadratic[i].a[d] * scale;
      for (int a = 0; a < 3; ++a) {
        double u0, du;
        if (!ramp_on_piece(j, a, u0, du)) continue;  // factor 1
        // smoothstep(u0 + du s) = 3u^2 - 2u^3
        const double ramp[4] = {u0 * u0 * (3 - 2 * u0), 6 * u0 * du * (1 - u0),
                                3 * du * du * (1 - 2 * u0), -2 * du * du * du};
        multiply_by_cubic(term, ramp);
      }
      g.n = std::max(g.n, term.n);
      for (int d = 0; d <= term.n; ++d) {  // the terms beyond its degree are zeros
        g.a[d] += term.a[d];
        magnitudes[d] += std::abs(term.a[d]);
      }
    }
    magnitude = std::accumulate(magnitudes, magnitudes + g.n + 1, 0.0);
    return kBlend;
  };

  // The face of the region's box the span enters (at t0) or leaves (at t1) through among
  // `faces` (bit 2a / 2a + 1: lo / hi on axis a), if any: computed as the clip computes it.
  auto face_at = [&](unsigned faces, double t, bool entering) {
    for (int a = 0; a < 3 && faces != 0; ++a) {
      if (dir[a] == 0) continue;
      const bool hi_side = (dir[a] < 0) == entering;  // entering through hi when moving down
      if (!(faces & (1u << (2 * a + (hi_side ? 1 : 0))))) continue;
      const double plane = hi_side ? region.box.hi[a] : region.box.lo[a];
      if ((plane - org[a]) * inv[a] == t) return 2 * a + (hi_side ? 1 : 0);
    }
    return -1;
  };
  // The fillers' sign at t (on a jump face: where the fitted cells' weights end).
  auto fillers_sign = [&](double t) {
    const Vec3 p = point(t);
    double sum = 0;
    for (std::uint64_t m = filler_mask; m != 0; m &= m - 1) {
      const int c = __builtin_ctzll(m);
      const std::uint32_t j = cand[c].cell;
      double w = 1;
      for (int a = 0; a < 3; ++a) w *= ramp(j, a, p[a]);
      sum += w * scaled_value(cells[j].surface, p);
    }
    return sum > 0 ? 1 : sum < 0 ? -1 : 0;
  };

  // Pieces front to back. A piece whose cells keep one strict sign has no root and the same
  // sign at both ends (the tolerance is far above rounding); on another one the polynomial's
  // roots are searched, and if it shows none while the point values at the piece's ends differ
  // in sign (a root within rounding of an end), f itself is bisected: a sign change between
  // the region's ends, seen the same from a neighbouring region at a shared face, is never lost.
  //
  // f jumps where the fitted cells' weights end and a filler's sign takes over: a jump face.
  // A strict sign of the fitted cells at the face against the fillers' opposite sign there is
  // a hit (a flat cap on that plane).
  double t_hit = 0;
  bool found = false;
  int cap_face = -1;   // a root face hit: its outward normal
  int jump_face = -1;  // a jump face hit: its axis' normal, toward the positive side
  int sign_before = 0;
  const double cap_tolerance = box_face_tolerance(box);
  if (region.root_faces != 0) {
    const int face = face_at(region.root_faces, t0, true);
    if (face >= 0 && canonical(t0) < cap_tolerance) t_hit = t0, found = true, cap_face = face;
  }
  const bool fitted = (active & ~filler_mask) != 0;
  const int entry_jump =
      fitted && region.jump_faces != 0 && t0 > r.tnear ? face_at(region.jump_faces, t0, true) : -1;
  int last_sign = 0;  // the strict sign of the last piece searched (0: none)
  for (int i = 0; i + 1 < break_count && !found; ++i) {
    const double ta = breaks[i], tb = breaks[i + 1];
    Poly g;
    double s = 0, magnitude = 0;
    std::uint32_t only = 0;
    int sign = 0;
    const Piece piece = piece_polynomial(ta, tb, g, only, sign, magnitude);
    last_sign = piece == kNoRoot ? sign : 0;
    if (i == 0 && entry_jump >= 0 && piece == kNoRoot) {
      const int before = fillers_sign(t0);
      if (before != 0 && before != sign) {
        t_hit = t0, found = true, jump_face = entry_jump, sign_before = before;
        break;
      }
    }
    if (piece == kNoRoot || piece == kBlendBounded) continue;  // no root, no sign change
    if (piece == kOneCell) {
      // Today's clipped kernel on the piece: the quadratic formula.
      LaneHit<double> h;
      if (intersect_quadric_on_span(cells[only].surface, r, ta, tb, true, h)) {
        t_hit = h.t, found = true;
        break;
      }
    } else if (first_root(g, s)) {
      t_hit = ta + s * (tb - ta), found = true;
      break;
    } else if (decisive_ends(g, magnitude)) {
      continue;  // no root, and f's values at the ends cannot differ in sign
    }
    const double ga = canonical(ta), gb = canonical(tb);
    if (ga == 0) {
      t_hit = ta, found = true;
    } else if (gb == gb && ga == ga && (ga > 0) != (gb > 0)) {
      double lo = ta, hi = tb;
      for (int step = 0; step < kBisectionSteps; ++step) {
        const double mid = 0.5 * lo + 0.5 * hi;
        if (!(mid > lo && mid < hi)) break;
        const double gm = canonical(mid);
        if ((gm > 0) == (ga > 0) && gm != 0)
          lo = mid;
        else
          hi = mid;
      }
      t_hit = hi, found = true;
    }
  }
  if (found && cap_face < 0 && jump_face < 0) {
    // A root within rounding of a face the region shares with another box (of this cell or
    // the next) may be found from both sides, each at its own bits. It belongs to the side the
    // crossing lies on by f's value at the face, which both sides compute alike (a function of
    // the point): the other side drops it, so whichever box a tracer tries first, one hit is
    // reported. Decided on the box's own faces, whatever tnear and tfar cut off the span. Not
    // on a root or jump face: no box lies beyond those.
    constexpr double inf = std::numeric_limits<double>::infinity();
    double f0 = -inf, f1 = inf;
    detail::clip_box_inv(r, inv, region.box, f0, f1);
    const double delta = 1e-9 * ((f1 - f0) + std::abs(f1));
    const unsigned shared = 0x3Fu & ~unsigned(region.root_faces | region.jump_faces);
    auto sign_at = [&](double t) {
      const double v = canonical(t);
      return v > 0 ? 1 : v < 0 ? -1 : 0;
    };
    if (t_hit >= f1 - delta && t_hit - 2 * delta >= f0 && face_at(shared, f1, false) >= 0 &&
        sign_at(f1) == sign_at(t_hit - 2 * delta))
      return false;  // f has not changed sign at the face yet: the next box's crossing
    if (t_hit <= f0 + delta && f0 + 2 * delta <= f1 && face_at(shared, f0, true) >= 0) {
      const int at_face = sign_at(f0);
      if (at_face == 0 || at_face == sign_at(t_hit + 2 * delta)) {  // the previous box's
        const double start = f0 + 2 * delta;
        return start <= t1 && search_region(cells, region, r, start, t1, hit);
      }
    }
  }
  if (!found && fitted && last_sign != 0 && region.jump_faces != 0 && t1 < r.tfar) {
    const int face = face_at(region.jump_faces, t1, false);
    const int after = face >= 0 ? fillers_sign(t1) : 0;
    if (after != 0 && after != last_sign)
      t_hit = t1, found = true, jump_face = face, sign_before = last_sign;
  }
  if (!found && region.root_faces != 0) {
    const int face = face_at(region.root_faces, t1, false);
    if (face >= 0 && canonical(t1) < cap_tolerance) t_hit = t1, found = true, cap_face = face;
  }
  if (!found) return false;

  const Vec3 p = point(t_hit);
  Vec3 grad;
  if (cap_face >= 0) {
    grad = Vec3::Zero();  // the root face's outward normal
    grad[cap_face / 2] = cap_face % 2 ? 1.0 : -1.0;
  } else if (jump_face >= 0) {
    // The cap's normal: its plane's axis, toward the positive side (the ray goes from sign
    // `sign_before` to the other one).
    const int a = jump_face / 2;
    grad = Vec3::Zero();
    grad[a] = (dir[a] > 0) == (sign_before < 0) ? 1.0 : -1.0;
  } else {
    grad = gradient_of(cells, blend_sums<true>(*this, cells, p, visit), p);
  }
  hit.t = t_hit;
  hit.gx = grad[0], hit.gy = grad[1], hit.gz = grad[2];
  detail::box_uv(box, p[0], p[1], p[2], grad[0], grad[1], grad[2], hit.u, hit.v);
  return true;
}

}  // namespace quadrics::core
