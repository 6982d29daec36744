#include "reconstruct/reconstruct.hpp"

#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>
#include <tbb/parallel_reduce.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <mutex>
#include <numbers>
#include <numeric>
#include <optional>
#include <stdexcept>
#include <string>

#include "quadric_core/blend.hpp"
#include "reconstruct/features.hpp"
#include "reconstruct/fit.hpp"
#include "reconstruct/morton.hpp"
#include "reconstruct/noise.hpp"
#include "reconstruct/point_errors.hpp"
#include "reconstruct/subdivision.hpp"
#include "reconstruct/support_pyramid.hpp"
#include "reconstruct/weights.hpp"
#include "reconstruct/zero_set.hpp"
#include "util/error.hpp"
#include "util/memory.hpp"
#include "util/progress.hpp"

namespace quadrics::reconstruction {
namespace {

// A fit uses about this many support points (between target/2 and 2 target): coarse cells
// take their support from a subsample level of the pyramid. A noisy cloud's fits average its
// noise over kNoisyFitTarget; a clean cloud's gain nothing from so many (bunny 1M, defaults: the
// same Chamfer, 6.5e-5, in 2/3 of the time with 512), so they take kCleanFitTarget.
constexpr std::size_t kCleanFitTarget = 512;
constexpr std::size_t kNoisyFitTarget = 1024;
// Noisy: the noise floor's level above this fraction of --error (the clean bunny's facets read
// 0.13 of the default error, 0.1 % noise 3.3). The noisy regime's fits also take the normals'
// slopes (fit_height_field). Above kFlatKernelFraction of --error, where the noise is most of
// the error, the support kernel defaults to the flatter Epanechnikov (unless --kernel says
// otherwise): more of its points average the noise, for some bias. Bunny 1M, 0.1 % noise,
// defaults: Chamfer 1.20e-4 -> 1.11e-4 with slopes and the B-spline, 9.6e-5 with Epanechnikov
// (and the looser noise floor, point_errors.cpp; README, "Noisy regime"). The armadillo scan's
// own roughness reads 1.9e-4: slopes and the B-spline there give 9.6e-5 (before 9.7e-5),
// Epanechnikov 1.01e-4 and twice the Hausdorff. Clean clouds keep positions only and the
// B-spline: there either costs accuracy (bunny 6.46e-5 -> 6.72e-5 with slopes, 6.90e-5 with
// Epanechnikov).
constexpr double kNoisyFraction = 0.5;
// The default support radii (of the cell's diagonal). On a clean cloud the smaller support
// follows the points closer (bunny 1M, defaults: 7,296 -> 6,342 functions, Chamfer 6.5e-5 ->
// 4.6e-5; at --error 0.001 Chamfer 2.2e-4 -> 1.0e-4 and a mean normal angle to the mesh of
// 2.3-2.7 -> 1.5-1.9 degrees over six views); 0.5 left a cap off the tip of an ear at the
// defaults (Hausdorff 1.8e-3). On a noisy cloud the larger averages more of the noise (bunny 1M,
// 0.1 % noise, defaults: Chamfer 9.6e-5 at 0.75, 1.2e-4 at 0.5).
constexpr double kCleanAlpha = 0.55;
// The clean support only where the noise is below this fraction of the error: the statue's
// cloud (noise 0.48 of --error 0.001, just under the noisy regime) grew bumps and a stray
// piece off a tusk at 0.55.
constexpr double kCleanSupportNoise = 0.25;
constexpr double kFlatKernelFraction = 1.0;
// Nodes holding more points than this recurse into their children as parallel tasks.
constexpr std::size_t kParallelGrain = 256;
constexpr std::size_t kAuxNeighbours = 6;  // MPU's k for the auxiliary points' distances
constexpr double kSupportGrowth = 1.5;
// A support radius this large covers the unit cube from any cell center inside it.
constexpr double kCoverAllRadius = 2.0;
// The two-sided error (surface_error): lines per axis of the zero-set sampling, cell points
// whose nearest neighbour gives the spacing, and the spacing a surface sample may lie from
// the nearest point without counting as error.
constexpr int kZeroSetLines = 5;
constexpr std::size_t kSpacingProbes = 8;
constexpr double kSpacingAllowance = 3;
constexpr int kSideProbes = 3;  // per axis, for side_error
// side_error compares G with the points' signed distance within this many allowances of them,
// where the blend's zero is decided: farther out a quadric grows faster than any distance, and
// the sign test alone holds (unbounded, the statue's cloud split toward stray pieces).
constexpr double kSteepReach = 2;
// try_general_quadric: a general quadric replaces a height field that fits kGeneralGain times
// farther from the cell's points; not tried where the height field is within 1e-3 of the error
// already.
constexpr double kGeneralGain = 4;
constexpr double kExactFraction = 1e-3;
constexpr double kAuxOffset = 0.25;  // of the cell's diagonal, for offset_aux_points
constexpr int kSignProbes = 5;       // per axis, for same_sides
constexpr std::size_t kScreenPoints = 128;
constexpr double kMinCheckedSpacings = 8;  // cells narrower than this many spacings pass
constexpr std::size_t kNoiseLevelMinPoints = 100000;
// A node with fewer points than kMinSplitPoints and no wider than kMinSplitSpacings point
// spacings does not split for its points' error: its children would be about the spacing,
// where a surface crossing them leaves some empty (holes in the blend's cover).
constexpr std::size_t kMinSplitPoints = 8;
constexpr double kMinSplitSpacings = 4;

// Normalizes the cloud into the unit cube in place (uniform scale, centered) and unit-normalizes
// its normals; fills the transform and the bounding-box diagonal in normalized units.
void normalize_cloud(io::PointCloud& cloud, core::Model& model) {
  using Bounds = std::array<double, 6>;  // min xyz, max xyz
  const Bounds empty{1e300, 1e300, 1e300, -1e300, -1e300, -1e300};
  const Bounds bounds = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, cloud.size()), empty,
      [&](const tbb::blocked_range<std::size_t>& r, Bounds b) {
        for (std::size_t i = r.begin(); i != r.end(); ++i) {
          const double p[3] = {cloud.x[i], cloud.y[i], cloud.z[i]};
          const double n[3] = {cloud.nx[i], cloud.ny[i], cloud.nz[i]};
          for (int a = 0; a < 3; ++a) {
            if (!std::isfinite(p[a]) || !std::isfinite(n[a]))
              quadrics::fail("reconstruct", "point " + std::to_string(i) +
                                                " has a non-finite coordinate or normal");
            b[std::size_t(a)] = std::min(b[std::size_t(a)], p[a]);
            b[std::size_t(a) + 3] = std::max(b[std::size_t(a) + 3], p[a]);
          }
        }
        return b;
      },
      [](Bounds a, const Bounds& b) {
        for (std::size_t k = 0; k < 3; ++k) a[k] = std::min(a[k], b[k]);
        for (std::size_t k = 3; k < 6; ++k) a[k] = std::max(a[k], b[k]);
        return a;
      });
  double scale = 0;
  for (std::size_t a = 0; a < 3; ++a) scale = std::max(scale, bounds[a + 3] - bounds[a]);
  // All points coincide: any scale maps them to the cube's center.
  if (!(scale > 0)) scale = 1;
  double diagonal2 = 0;
  Vec3 offset;
  for (std::size_t a = 0; a < 3; ++a) {
    offset[a] = 0.5 * (bounds[a] + bounds[a + 3]) - 0.5 * scale;
    const double extent = (bounds[a + 3] - bounds[a]) / scale;
    diagonal2 += extent * extent;
  }
  model.transform = core::ModelTransform(scale, offset);
  model.diagonal = std::sqrt(diagonal2);
  const core::ModelTransform& transform = model.transform;
  tbb::parallel_for(std::size_t(0), cloud.size(), [&](std::size_t i) {
    auto to_unit = [&](float v, int a) {
      return float(std::clamp(transform.to_normalized(double(v), a), 0.0, 1.0));
    };
    cloud.x[i] = to_unit(cloud.x[i], 0);
    cloud.y[i] = to_unit(cloud.y[i], 1);
    cloud.z[i] = to_unit(cloud.z[i], 2);
    const double nx = cloud.nx[i], ny = cloud.ny[i], nz = cloud.nz[i];
    const double length = std::sqrt(nx * nx + ny * ny + nz * nz);
    if (length > 0) {
      cloud.nx[i] = float(nx / length), cloud.ny[i] = float(ny / length);
      cloud.nz[i] = float(nz / length);
    }
  });
}

// Reorders the normalized cloud along the Morton curve, x the most significant axis. The
// spatial-median kD-tree of the unit cube splits x, y, z, x, ... at the same bit boundaries,
// so every node's points become a contiguous run of memory: the per-level error and partition
// passes stream instead of missing the cache on every point, and support queries (ascending
// by index) read nearby memory. Ties keep the input order, so the order is deterministic.
void sort_spatially(io::PointCloud& cloud) {
  const std::size_t n = cloud.size();
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keys(n);
  tbb::parallel_for(std::size_t(0), n, [&](std::size_t i) {
    auto quantize = [](float v) {
      return std::uint64_t(std::clamp(double(v) * 2097152.0, 0.0, 2097151.0));
    };
    const std::uint64_t code = spread_bits(quantize(cloud.x[i])) << 2 |
                               spread_bits(quantize(cloud.y[i])) << 1 |
                               spread_bits(quantize(cloud.z[i]));
    keys[i] = {code, std::uint32_t(i)};
  });
  tbb::parallel_sort(keys.begin(), keys.end());  // keys are unique: the result is unique
  auto permute = [&](std::vector<float>& values) {
    std::vector<float> sorted(n);
    tbb::parallel_for(std::size_t(0), n,
                      [&](std::size_t i) { sorted[i] = values[keys[i].second]; });
    values.swap(sorted);
  };
  for (auto* values : {&cloud.x, &cloud.y, &cloud.z, &cloud.nx, &cloud.ny, &cloud.nz})
    permute(*values);
}

// The tree as built by parallel tasks; flattened into Model::nodes afterwards.
struct BuildNode {
  core::TreeNode node;
  std::unique_ptr<BuildNode> low, high;
};

// A node left for the second phase, with everything build() needs to resume it.
struct Deferred {
  BuildNode* out = nullptr;
  Box3 box;
  std::span<std::uint32_t> points;
  int depth = 0;
  double expected_support = 0;
};

class Frontier {
 public:
  void add(const Deferred& d) {
    std::lock_guard lock(mutex_);
    nodes_.push_back(d);
  }
  std::vector<Deferred> take() {
    std::lock_guard lock(mutex_);
    return std::move(nodes_);
  }

 private:
  std::mutex mutex_;
  std::vector<Deferred> nodes_;
};

bool is_noisy(double noise, double eps) { return noise > kNoisyFraction * eps; }
core::WeightKernel default_kernel(double noise, double eps) {
  return noise > kFlatKernelFraction * eps ? core::WeightKernel::Epanechnikov
                                           : core::WeightKernel::BSpline;
}

// Calls visit(q) at the points of an n^3 grid over `box` (n >= 2 with `nodes`) while it
// returns true: the centres of its n^3 cells, or with `nodes` its nodes from corner to corner.
// Returns whether every call returned true.
template <class Visit>
bool visit_grid(const Box3& box, int n, bool nodes, Visit visit) {
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        const int cell[3] = {i, j, k};
        Vec3 q;
        for (int a = 0; a < 3; ++a)
          q[a] = box.lo[a] + (nodes ? double(cell[a]) / (n - 1) : (cell[a] + 0.5) / n) *
                                 (box.hi[a] - box.lo[a]);
        if (!visit(q)) return false;
      }
  return true;
}

// The levels of `pyramid` holding at least `target` points (level 0 always counts).
int usable_levels(const SupportPyramid& pyramid, std::size_t target) {
  int levels = 1;
  while (levels < pyramid.levels() && pyramid.cloud(levels).size() >= target) ++levels;
  return levels;
}

class TreeBuilder {
 public:
  TreeBuilder(const io::PointCloud& cloud, const SupportPyramid& pyramid,
              const core::ReconstructOptions& options, double eps, double noise,
              util::ProgressBar& progress)
      : cloud_(cloud),
        pyramid_(pyramid),
        options_(options),
        eps_(eps),
        noise_(noise),
        noisy_(is_noisy(noise, eps)),
        fit_target_(noisy_ ? kNoisyFitTarget : kCleanFitTarget),
        levels_(usable_levels(pyramid, fit_target_)),
        progress_(progress) {}

  // `expected_support`: the parent's full-support size, a guess for this cell's. With a
  // frontier (phase 1), nodes whose support needs level 0 of the pyramid are deferred to it.
  void build(BuildNode& out, const Box3& box, std::span<std::uint32_t> points, int depth,
             double expected_support, Frontier* frontier) const {
    core::TreeNode& node = out.node;
    node.surface.box = box;
    node.depth = std::uint8_t(depth);
    node.point_count = std::uint32_t(points.size());
    if (points.empty()) return;  // Empty: no surface, no fit
    const double parent_support = expected_support;
    FitSample support;
    const std::optional<reconstruction::QuadricFit> fit =
        fit_cell(box, points.size(), expected_support, frontier == nullptr, false, &support);
    if (!fit) {
      frontier->add({&out, box, points, depth, parent_support});
      return;
    }
    node.surface = *fit;
    node.surface.box = box;
    PointErrors errors = point_errors(*fit, box, points);
    try_general_quadric(node.surface, errors, support, points);
    if (errors.max > eps_) try_feature(node.surface, errors, support, points);
    node.error = errors.max;
    // The points say stop when they meet the error, or when nothing but noise is left to fit
    // (at_noise_floor). A node whose one point is off its surface cannot be helped by a split.
    const bool points_fit = !(node.error > eps_) || at_noise_floor(errors, noise_, eps_);
    const bool below_limit = depth < int(options_.max_depth);
    if (points_fit || !below_limit || points.size() < 2 || at_spacing(box, points, frontier)) {
      // A leaf, if its surface is near the points too: that needs level 0's index (phase 2).
      if (frontier) {
        frontier->add({&out, box, points, depth, parent_support});
        return;
      }
      const bool surface_fits = accept_surface(node, points, parent_support, below_limit);
      // One whose surface strays from its points splits whatever its count, to max_depth.
      if (surface_fits || !below_limit || !points_fit) {
        progress_.advance(points.size());
        return;
      }
    }
    const SplitPlane plane = choose_split(options_.split, box, cloud_, points);
    node.split_axis = std::uint8_t(plane.axis);
    node.split = plane.position;
    const std::size_t low_count = partition_points(cloud_, points, plane);
    // Plain variables, not structured bindings: clang 14 cannot capture those in lambdas.
    const auto halves = split_box(box, plane);
    const Box3 low_box = halves.first;
    const Box3 high_box = halves.second;
    out.low = std::make_unique<BuildNode>();
    out.high = std::make_unique<BuildNode>();
    // A child's support shrinks roughly with its cell's surface area (~0.6 for a halved cube).
    const double child_support = 0.6 * expected_support;
    auto build_low = [&] {
      build(*out.low, low_box, points.first(low_count), depth + 1, child_support, frontier);
    };
    auto build_high = [&] {
      build(*out.high, high_box, points.subspan(low_count), depth + 1, child_support, frontier);
    };
    if (points.size() > kParallelGrain) {
      tbb::parallel_invoke(build_low, build_high);
    } else {
      build_low();
      build_high();
    }
  }

 private:
  // The cell's support from the pyramid level that gives between fit_target_/2 and 2 fit_target_
  // points (level 0 below that), weighted by the kernel around the cell center. `expected` is
  // a guess of the full support's size (from the parent's) to start at the right level; it is
  // updated to this cell's measured full-support estimate for the children. Returns the level
  // used, or nothing when it would be level 0 and `allow_base` is false.
  std::optional<int> gather_support(const Box3& box, std::size_t cell_points, double& expected,
                                    bool allow_base, FitSample& sample,
                                    std::size_t& support) const {
    const Vec3 center = box.center();
    double radius = *options_.alpha * box.diagonal();
    // A support of the whole cloud is asked for: take it at once, not by growing to it.
    if (options_.min_points >= pyramid_.cloud(0).size()) radius = kCoverAllRadius;
    int level = 0;
    // The support holds at least the cell's points (they lie within diagonal/2 of the center).
    double guess = std::max(expected, double(cell_points));
    for (; level + 1 < levels_ && guess > 2.0 * double(fit_target_); guess /= 4) ++level;
    if (level == 0 && !allow_base) return std::nullopt;
    std::vector<std::uint32_t> ids;
    int direction = 0;  // moves between levels go one way only, so the loop ends
    for (int attempt = 0; attempt < 64; ++attempt) {
      pyramid_.index(level).within_radius(center, radius, ids);
      if (ids.size() > 2 * fit_target_ && level + 1 < levels_ && direction >= 0) {
        ++level, direction = 1;
      } else if (ids.size() < fit_target_ / 2 && level > 0 && direction <= 0) {
        if (level == 1 && !allow_base) return std::nullopt;
        --level, direction = -1;
      } else if (level == 0 && ids.size() < options_.min_points && radius < kCoverAllRadius) {
        radius *= kSupportGrowth;
      } else {
        break;
      }
    }
    expected = double(ids.size()) * std::pow(4.0, level);
    support = ids.size();
    const io::PointCloud& source = pyramid_.cloud(level);
    sample.clear();
    sample.points.reserve(ids.size()), sample.normals.reserve(ids.size());
    sample.weights.reserve(ids.size());
    for (std::uint32_t i : ids) {
      const Vec3 p{source.x[i], source.y[i], source.z[i]};
      const double dx = p[0] - center[0], dy = p[1] - center[1], dz = p[2] - center[2];
      const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
      sample.add(p, {source.nx[i], source.ny[i], source.nz[i]},
                 kernel_weight(*options_.kernel, r, radius));
    }
    return level;
  }

  // MPU auxiliary points: the cell's 8 corners and center, kept when their 6 nearest input
  // points agree on which side they are. Neighbours come from the support's pyramid level (the
  // full cloud for fine cells; coarse cells' corners are far from the surface anyway).
  std::vector<AuxPoint> aux_points(const Box3& box, int level) const {
    std::vector<AuxPoint> aux;
    for (int corner = 0; corner <= 8; ++corner)
      if (auto a = side_at(corner < 8 ? box.corner(corner) : box.center(), level))
        aux.push_back(*a);
    return aux;
  }

  // q's signed distance as its kAuxNeighbours nearest points of pyramid level `level` see it
  // (make_aux_point), or nothing where they disagree on the side.
  std::optional<AuxPoint> side_at(const Vec3& q, int level) const {
    const io::PointCloud& source = pyramid_.cloud(level);
    std::vector<std::uint32_t> ids;
    std::vector<float> distances;
    pyramid_.index(level).nearest(q, kAuxNeighbours, ids, distances);
    std::array<Vec3, kAuxNeighbours> points, normals;  // no allocation: called per probe
    const std::size_t count = std::min(ids.size(), points.size());
    for (std::size_t l = 0; l < count; ++l) {
      points[l] = source.point(ids[l]);
      normals[l] = source.normal(ids[l]);
    }
    return make_aux_point(q, std::span(points).first(count), std::span(normals).first(count));
  }

  // With `bivariate_only`, the bivariate fit even where the normals fold. `keep`: where the
  // support is left for a feature fit.
  std::optional<reconstruction::QuadricFit> fit_cell(const Box3& box, std::size_t cell_points,
                                                     double& expected_support, bool allow_base,
                                                     bool bivariate_only = false,
                                                     FitSample* keep = nullptr) const {
    FitSample local;
    FitSample& sample = keep ? *keep : local;
    std::size_t support = 0;
    const std::optional<int> level =
        gather_support(box, cell_points, expected_support, allow_base, sample, support);
    if (!level) return std::nullopt;
    const WeightedMoments moments = weighted_moments(sample);
    const bool folds = moments.min_normal_cos <= 0;  // max normal angle >= pi/2
    if (support > options_.min_points && folds && !bivariate_only) {
      const std::vector<AuxPoint> aux = aux_points(box, *level);
      if (auto general = fit_general(sample, moments.center, aux)) return *general;
    }
    return fit_bivariate(sample, moments.center, moments.normal, noisy_);
  }

  // The two-sided error of a node about to become a leaf (node.error holds the points' side):
  // its surface near the cell must lie near the points as well (surface_error); node.error
  // becomes the larger of the two. A general fit that fails there is replaced by the bivariate
  // one when that one passes and fits the points no worse, or is the better of the two on a
  // node that cannot split. Returns whether the surface (as kept) passes.
  bool accept_surface(core::TreeNode& node, std::span<const std::uint32_t> points,
                      double expected_support, bool can_split) const {
    const Box3& box = node.surface.box;
    const double points_error = node.error;
    const double surface = surface_error(node.surface, points);
    node.error = std::max(points_error, surface);
    if (!(surface > eps_)) return true;
    ++rejected_;
    if (node.surface.kind != core::CellKind::General) return false;
    std::optional<reconstruction::QuadricFit> bivariate =
        fit_cell(box, points.size(), expected_support, true, true);
    if (!bivariate) return false;
    bivariate->box = box;
    const double bivariate_points = max_error(*bivariate, points);
    const double bivariate_surface = surface_error(*bivariate, points);
    const bool passes =
        !(bivariate_surface > eps_) && !(bivariate_points > std::max(eps_, points_error));
    const double error = std::max(bivariate_points, bivariate_surface);
    if (passes || (!can_split && error < node.error)) {
      node.surface = *bivariate;
      node.error = error;
    }
    return passes;
  }

  // How far the fit's surface near its cell strays from the points, beyond their spacing: the
  // largest distance from a sample of its zero set (sample_zero_set) to the nearest input
  // point, less kSpacingAllowance times the cell's mean nearest-neighbour spacing, or the
  // largest side_error. A quadric
  // sheet with no points near it (a spurious branch of a general quadric, a height field
  // running past the data) makes it large; a surface through the points keeps it near 0.
  double surface_error(const reconstruction::QuadricFit& fit,
                       std::span<const std::uint32_t> points) const {
    const PointIndex& index = pyramid_.index(0);
    std::vector<std::uint32_t> ids;
    std::vector<float> d2;
    const double spacing = point_spacing(points);
    // A cell a few spacings wide cannot hold a sheet far from its points, and its fit, from a
    // handful of neighbours, is not worth refining on its extrapolation.
    double extent = 0;
    for (int a = 0; a < 3; ++a) extent = std::max(extent, fit.box.extent(a));
    if (extent < kMinCheckedSpacings * spacing) return 0;
    // The blend weighs the quadric up to a margin beyond its box (at most the default's, a
    // fraction of the cell's own extent): its surface there counts too. A sample outside the
    // box may lie as far again from the points as from the box along the surface (a surface
    // running past the data's edge, as an open scan's border, is not an error), but not across
    // it: its distance to the nearest point along its own normal counts in full. Without that,
    // a height field bending off its neighbours' points in the band (bunny 1M, --error 3e-4
    // --alpha 0.55: a sheet 0.025 out, Hausdorff 1.5e-2) passed as a border.
    const Box3 reach = blend_reach(fit.box);
    std::vector<Vec3> samples;
    sample_zero_set(fit, reach, kZeroSetLines, samples);
    double worst = 0;
    for (const Vec3& s : samples) {
      index.nearest(s, 1, ids, d2);
      if (d2.empty()) continue;
      double outside = 0;
      for (int a = 0; a < 3; ++a)
        outside = std::max({outside, fit.box.lo[a] - s[a], s[a] - fit.box.hi[a]});
      const Vec3 grad = fit.gradient(s);
      const double length = grad.norm();
      const double across =
          length > 0 ? std::abs(grad.dot(cloud_.point(ids[0]) - s)) / length : 0.0;
      worst = std::max({worst, std::sqrt(double(d2[0])) - outside, across});
    }
    const double allowance = kSpacingAllowance * spacing;
    return std::max({0.0, worst - allowance, side_error(fit, reach, allowance)});
  }

  // The box grown by the blend's largest margin, where the blend weighs the cell's function.
  static Box3 blend_reach(const Box3& box) {
    Box3 reach = box;
    for (int a = 0; a < 3; ++a) {
      const double margin = core::Blend::kMarginFraction * box.extent(a);
      reach.lo[a] -= margin, reach.hi[a] += margin;
    }
    return reach;
  }

  // The mean distance from up to kSpacingProbes of the points (spread over the list) to their
  // nearest other point, on level 0's index.
  double point_spacing(std::span<const std::uint32_t> points) const {
    const PointIndex& index = pyramid_.index(0);
    std::vector<std::uint32_t> ids;
    std::vector<float> d2;
    double spacing = 0;
    const std::size_t probes = std::min<std::size_t>(points.size(), kSpacingProbes);
    for (std::size_t i = 0; i < probes; ++i) {
      index.nearest(cloud_.point(points[i * points.size() / probes]), 2, ids, d2);
      if (d2.size() == 2) spacing += std::sqrt(double(d2[1]));
    }
    return probes ? spacing / double(probes) : 0.0;
  }

  // Whether a node is down to the point spacing (kMinSplitPoints). Only in phase 2, where
  // level 0's index exists (phase 1 never holds nodes this small: their supports need level 0).
  bool at_spacing(const Box3& box, std::span<const std::uint32_t> points,
                  const Frontier* frontier) const {
    if (frontier || points.size() >= kMinSplitPoints) return false;
    double extent = 0;
    for (int a = 0; a < 3; ++a) extent = std::max(extent, box.extent(a));
    return extent < kMinSplitSpacings * point_spacing(points);
  }

  // The quadric must also tell inside from outside where the blend weighs it, and roughly how
  // far: on a grid of probes over `reach`, where the nearest points agree on the side
  // (make_aux_point: their signed distance d),
  // - where the probe lies farther than `allowance` from them, F must have their sign;
  // - within kSteepReach allowances of the points, G (F in normalized units, as the blend
  //   weighs it) may stray from d by `allowance` plus |d|, no more.
  // Returns the largest amount by which a probe fails (0 when none): a height field curving
  // away from the data, or a general quadric's other branch, claims space the points say is
  // outside; a steep one outweighs its neighbours in the band. Without the second test, a
  // general quadric at the tip of the bunny's ear (G = -0.03 where the points said +0.0025, at
  // weight 0.08) pulled the blended surface 2.5e-3 off the data (bunny 1M at --alpha 0.5, with
  // the test over the whole reach: Hausdorff 1.6e-3 -> 3.7e-4 of the diagonal).
  double side_error(const reconstruction::QuadricFit& fit, const Box3& reach,
                    double allowance) const {
    double worst = 0;
    visit_grid(reach, kSideProbes, false, [&](const Vec3& q) {
      const std::optional<AuxPoint> side = side_at(q, 0);
      if (!side) return true;
      const double d = side->distance, g = fit.eval(q) / fit.frame.inv_scale;
      if (std::abs(d) > allowance && (g > 0) != (d > 0)) worst = std::max(worst, std::abs(d));
      if (std::abs(d) <= kSteepReach * allowance)
        worst = std::max(worst, std::abs(g - d) - allowance - std::abs(d));
      return true;
    });
    return worst;
  }

  PointErrors point_errors(const reconstruction::QuadricFit& fit, const Box3& box,
                           std::span<const std::uint32_t> points) const {
    return reconstruction::point_errors(fit, box, cloud_, points);
  }
  double max_error(const reconstruction::QuadricFit& fit,
                   std::span<const std::uint32_t> points) const {
    return point_errors(fit, fit.box, points).max;
  }

  // A general quadric in place of a height field `surface` where it fits the cell's points
  // kGeneralGain times closer: a cylinder, a cone, a sphere, which a height field only
  // approximates (to the error, where the quadric is exact). It must keep the height field's inside
  // and outside wherever the blend weighs the cell, beyond twice the height field's error: a
  // quadric curving back within the margin (at an open scan's border) would claim the empty
  // neighbours' side and cap them. `errors` follows.
  void try_general_quadric(core::ClippedQuadric& surface, PointErrors& errors,
                           const FitSample& support, std::span<const std::uint32_t> points) const {
    // Judged on the cell's own points: at least --min-points of them (a max over a few says
    // nothing of the quadric's sheets between them).
    if (surface.kind != core::CellKind::Bivariate || points.size() < options_.min_points) return;
    if (!(errors.max > kExactFraction * eps_)) return;  // a plane stays one plane
    const std::vector<AuxPoint> aux =
        offset_aux_points(support, kAuxOffset * surface.box.diagonal());
    // The support's center of approximation, where fit_cell centred the height field's frame.
    const Vec3 center = surface.frame.center;
    const double bound = errors.max / kGeneralGain;
    auto fit = [&](const FitSample& sample) {
      std::optional<reconstruction::QuadricFit> general = fit_general(sample, center, aux, true);
      if (general) general->box = surface.box;
      return general;
    };
    // Screened on kScreenPoints of the support first (within twice the bound): most height
    // fields are not beaten, and the screen costs a fraction of the full fit.
    if (support.size() > 2 * kScreenPoints) {
      FitSample sparse;
      const std::size_t stride = support.size() / kScreenPoints;
      for (std::size_t i = 0; i < support.size(); i += stride)
        sparse.add(support.points[i], support.normals[i], support.weights[i]);
      const std::optional<reconstruction::QuadricFit> rough = fit(sparse);
      if (!rough || !fits_within(*rough, cloud_, points, 2 * bound)) return;
    }
    std::optional<reconstruction::QuadricFit> general = fit(support);
    if (!general) return;
    if (!fits_within(*general, cloud_, points, bound)) return;
    if (!same_sides(surface, *general, blend_reach(surface.box), 2 * errors.max)) return;
    surface = *general;
    errors = point_errors(surface, surface.box, points);
  }

  // Whether `b` has `a`'s sign at the probes of a kSignProbes^3 grid over `reach` (corners
  // included) that lie farther than `tolerance` from a's surface (Taubin distance).
  static bool same_sides(const core::ClippedQuadric& a, const core::ClippedQuadric& b,
                         const Box3& reach, double tolerance) {
    return visit_grid(reach, kSignProbes, true, [&](const Vec3& q) {
      return !(a.taubin_distance(q) > tolerance) || (a.eval(q) > 0) == (b.eval(q) > 0);
    });
  }

  // A sharp-feature fit (features.hpp) in place of the smooth `surface` when the support's
  // normals form separate groups and it fits the cell's points better; `errors` follows.
  void try_feature(core::ClippedQuadric& surface, PointErrors& errors, const FitSample& support,
                   std::span<const std::uint32_t> points) const {
    if (!(options_.sharp_angle > 0)) return;
    const std::optional<NormalClusters> clusters =
        cluster_normals(support, options_.sharp_angle * std::numbers::pi / 180);
    if (!clusters) return;
    std::optional<reconstruction::QuadricFit> feature =
        fit_feature(support, *clusters, surface.box.center());
    if (!feature) return;
    feature->box = surface.box;
    const PointErrors feature_errors = point_errors(*feature, surface.box, points);
    if (!(feature_errors.max < errors.max)) return;
    surface = *feature;
    errors = feature_errors;
  }

  const io::PointCloud& cloud_;
  const SupportPyramid& pyramid_;
  const core::ReconstructOptions& options_;
  double eps_;
  double noise_;            // the noise floor's level: estimate_noise, or options.noise
  bool noisy_;              // the noisy regime (kNoisyFraction)
  std::size_t fit_target_;  // support points a fit aims at
  int levels_;              // the pyramid's levels of at least fit_target_ points
  util::ProgressBar& progress_;
  mutable std::atomic<std::size_t> rejected_{0};

 public:
  // Nodes whose points met the error but whose surface did not (surface_error).
  std::size_t rejected_fits() const { return rejected_; }
};

// Depth-first layout: a node's two children are adjacent (first_child, first_child + 1) and
// each child's subtree follows in order.
void flatten(BuildNode& build, std::uint32_t self, core::Model& model) {
  model.nodes[self] = build.node;
  if (!build.low) return;
  const auto first_child = std::uint32_t(model.nodes.size());
  model.nodes[self].first_child = first_child;
  model.nodes.resize(model.nodes.size() + 2);
  flatten(*build.low, first_child, model);
  build.low.reset();
  flatten(*build.high, first_child + 1, model);
  build.high.reset();
}

void fill_stats(const core::Model& model, double eps, ReconstructStats& stats) {
  stats.points = model.point_count;
  stats.nodes = model.nodes.size();
  for (const core::TreeNode& node : model.nodes) {
    stats.depth_reached = std::max<std::size_t>(stats.depth_reached, node.depth);
    if (!node.is_leaf()) continue;
    if (!node.has_fit()) {
      ++stats.empty_leaves;
      continue;
    }
    ++stats.leaves;
    switch (node.surface.kind) {
      case core::CellKind::General:
        ++stats.general;
        break;
      case core::CellKind::Edge:
        ++stats.edge;
        break;
      case core::CellKind::Corner:
        ++stats.corner;
        break;
      default:
        ++stats.bivariate;
    }
    if (model.diagonal > 0)
      stats.max_leaf_error = std::max(stats.max_leaf_error, node.error / model.diagonal);
    if (!(node.error > eps)) continue;
    if (node.depth >= model.options.max_depth)
      ++stats.leaves_at_max_depth;
    else if (node.point_count < kMinSplitPoints)
      ++stats.leaves_few_points;
    else
      ++stats.noise_floor_leaves;  // the only other reason a node over the error stops
  }
}

}  // namespace

void validate(const core::ReconstructOptions& options) {
  auto fail = [](const std::string& what) { quadrics::fail("reconstruct: invalid option", what); };
  if (!(options.error >= 0) || !std::isfinite(options.error))
    fail("--error must be a finite fraction >= 0 of the bounding-box diagonal");
  if (options.max_depth > 64) fail("--max-depth must be at most 64");
  if (options.min_points < 1) fail("--min-points must be at least 1");
  if (options.alpha && !(*options.alpha > 0 && std::isfinite(*options.alpha)))
    fail("--alpha must be > 0");
  if (options.kernel && !core::is_known(*options.kernel)) fail("unknown kernel");
  if (!core::is_known(options.split)) fail("unknown split rule");
  if (!(options.sharp_angle >= 0 && options.sharp_angle < 90))
    fail("--sharp-angle must be in [0, 90) degrees (0: no sharp features)");
  if (options.noise && !(*options.noise >= 0 && std::isfinite(*options.noise)))
    fail("--noise must be a finite fraction >= 0 of the bounding-box diagonal (0: no floor)");
}

core::Model reconstruct(io::PointCloud cloud, const core::ReconstructOptions& options,
                        ReconstructStats* stats, bool show_progress) {
  const auto start = std::chrono::steady_clock::now();
  validate(options);
  if (cloud.empty()) quadrics::fail("reconstruct", "the cloud has no points");
  if (!cloud.has_normals())
    quadrics::fail("reconstruct",
                   "the cloud has no normals (estimate them with `quadrics normals`)");
  if (cloud.size() >= std::size_t(std::numeric_limits<std::uint32_t>::max()))
    quadrics::fail("reconstruct", "more than 2^32 - 1 points");

  core::Model model;
  // No support holds more points than the cloud: every cell's would grow to the whole cloud
  // and fit nothing local (1e9 on 50k points ran for minutes). The default stays allowed, so a
  // tiny cloud is fitted from all its points.
  if (options.min_points > cloud.size() &&
      options.min_points > core::ReconstructOptions{}.min_points)
    quadrics::fail("--min-points", std::to_string(options.min_points) +
                                       " is more than the cloud's " + std::to_string(cloud.size()) +
                                       " points");
  model.options = options;
  model.point_count = cloud.size();
  normalize_cloud(cloud, model);
  sort_spatially(cloud);
  const double eps = options.error * model.diagonal;

  SupportPyramid pyramid(cloud, std::min(kCleanFitTarget, kNoisyFitTarget));
  // The noise, from the first subsample level when it is dense enough that 64 neighbours stay
  // local (level 0's index is built alongside phase 1); a smaller cloud builds level 0's index
  // now, cheaply, and uses it.
  const int noise_level =
      pyramid.levels() > 1 && pyramid.cloud(1).size() >= kNoiseLevelMinPoints ? 1 : 0;
  if (noise_level == 0) pyramid.build_base_index();
  const double noise = options.noise
                           ? *options.noise * model.diagonal
                           : estimate_noise(pyramid.cloud(noise_level), pyramid.index(noise_level));
  model.options.kernel = options.kernel.value_or(default_kernel(noise, eps));
  model.options.alpha =
      options.alpha.value_or(noise > kCleanSupportNoise * eps ? core::kMpuAlpha : kCleanAlpha);
  std::vector<std::uint32_t> order(cloud.size());
  std::iota(order.begin(), order.end(), 0u);
  util::ProgressBar progress("reconstruct", cloud.size(), show_progress);
  BuildNode root;
  const Box3 unit_cube{{0, 0, 0}, {1, 1, 1}};
  // The builder reads the resolved options: the kernel, once chosen, lives in the model only.
  const TreeBuilder builder(cloud, pyramid, model.options, eps, noise, progress);
  // Phase 1: the coarse nodes, whose supports come from subsample levels, while level 0's
  // index builds alongside. Phase 2: the deferred nodes that need level 0, in parallel.
  // Which phase fits a node changes nothing in its result.
  Frontier frontier;
  tbb::parallel_invoke(
      [&] {
        if (noise_level > 0) pyramid.build_base_index();
      },
      [&] { builder.build(root, unit_cube, order, 0, 0, &frontier); });
  std::vector<Deferred> deferred = frontier.take();
  tbb::parallel_for(std::size_t(0), deferred.size(), std::size_t(1), [&](std::size_t k) {
    const Deferred& d = deferred[k];
    builder.build(*d.out, d.box, d.points, d.depth, d.expected_support, nullptr);
  });
  progress.finish();

  model.nodes.resize(1);
  flatten(root, 0, model);
  if (stats) {
    *stats = ReconstructStats{};
    fill_stats(model, eps, *stats);
    stats->rejected_fits = builder.rejected_fits();
    stats->noise = model.diagonal > 0 ? noise / model.diagonal : 0;
    stats->seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    stats->peak_memory_bytes = util::peak_memory_bytes();
  }
  return model;
}

}  // namespace quadrics::reconstruction
