#include "reconstruct/features.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace quadrics::reconstruction {
namespace {

using core::kMaxSheets;
using core::SheetOp;

// k-means rounds after the seeding: enough for groups as separated as the test demands.
constexpr int kRefinements = 3;

// The index of the weighted normal minimizing `score` (the first on ties), or -1.
template <class Score>
int argmin_normal(const FitSample& sample, Score score) {
  int best = -1;
  double best_score = INFINITY;
  for (std::size_t i = 0; i < sample.size(); ++i) {
    if (!(sample.weights[i] > 0)) continue;
    const double s = score(sample.normals[i]);
    if (s < best_score) best_score = s, best = int(i);
  }
  return best;
}

// Each weighted point's nearest mean (largest dot product; the first on ties).
void assign(const FitSample& sample, NormalClusters& c) {
  for (std::size_t i = 0; i < sample.size(); ++i) {
    c.label[i] = -1;
    if (!(sample.weights[i] > 0)) continue;
    double best = -INFINITY;
    for (int k = 0; k < c.count; ++k) {
      const double d = c.mean[k].dot(sample.normals[i]);
      if (d > best) best = d, c.label[i] = k;
    }
  }
}

// Whether the pair's sheets face each other as a convex crease (each group lies inside the
// other's sheet: max) rather than a concave one (min): the sign of F_a at b's points plus F_b at
// a's, weighted.
bool convex_pair(const core::Quadric& a, const core::Quadric& b, const Vec3& centroid_a,
                 const Vec3& centroid_b) {
  return a.eval(centroid_b) + b.eval(centroid_a) < 0;
}

}  // namespace

std::optional<NormalClusters> cluster_normals(const FitSample& sample, double sharp_angle) {
  const double cos_sharp = std::cos(sharp_angle), cos_tight = std::cos(0.5 * sharp_angle);
  const WeightedMoments moments = weighted_moments(sample);
  if (!(moments.min_normal_cos < cos_sharp)) return std::nullopt;  // all within the angle
  NormalClusters c;
  c.label.assign(sample.size(), -1);
  // Farthest-point seeds: the normal farthest from the mean, then repeatedly the normal
  // farthest from every seed so far, while it is more than the angle from all of them.
  const int first = argmin_normal(sample, [&](const Vec3& n) { return n.dot(moments.normal); });
  if (first < 0) return std::nullopt;
  c.mean[c.count++] = sample.normals[std::size_t(first)];
  for (;;) {
    auto nearest_seed = [&](const Vec3& n) {
      double d = -INFINITY;
      for (int k = 0; k < c.count; ++k) d = std::max(d, c.mean[k].dot(n));
      return d;
    };
    const int next = argmin_normal(sample, nearest_seed);
    if (!(nearest_seed(sample.normals[std::size_t(next)]) < cos_sharp)) break;
    if (c.count == kMaxSheets) return std::nullopt;  // more directions than a corner holds
    c.mean[c.count++] = sample.normals[std::size_t(next)];
  }
  if (c.count < 2) return std::nullopt;
  for (int round = 0; round < kRefinements; ++round) {
    assign(sample, c);
    Vec3 sum[kMaxSheets];
    for (int k = 0; k < c.count; ++k) sum[k] = Vec3::Zero();
    for (std::size_t i = 0; i < sample.size(); ++i)
      if (c.label[i] >= 0) sum[c.label[i]] += sample.weights[i] * sample.normals[i];
    for (int k = 0; k < c.count; ++k) {
      if (!(sum[k].norm() > 0)) return std::nullopt;
      c.mean[k] = sum[k].normalized();
    }
  }
  assign(sample, c);
  int members[kMaxSheets] = {};
  for (std::size_t i = 0; i < sample.size(); ++i) {
    const int k = c.label[i];
    if (k < 0) continue;
    ++members[k];
    if (c.mean[k].dot(sample.normals[i]) < cos_tight) return std::nullopt;  // a gradual turn
  }
  for (int k = 0; k < c.count; ++k) {
    if (members[k] < kMinClusterPoints) return std::nullopt;
    for (int j = k + 1; j < c.count; ++j)
      if (!(c.mean[k].dot(c.mean[j]) < cos_sharp)) return std::nullopt;
  }
  return c;
}

core::Quadric reframe(const core::Quadric& q, const core::LocalFrame& from,
                      const core::LocalFrame& to) {
  // x_from = r x_to + t with r = from.inv_scale / to.inv_scale, t = (to.center - from.center)
  // from.inv_scale; with F = x^T M x + 2 m.x + j, F(r x + t) / r has matrix r M, linear part
  // M t + m and constant (t^T M t + 2 m.t + j) / r.
  const auto& c = q.c;
  Eigen::Matrix3d M;
  M << c[0], c[1], c[2], c[1], c[4], c[5], c[2], c[5], c[7];
  const Eigen::Vector3d m(c[3], c[6], c[8]);
  const double r = from.inv_scale / to.inv_scale;
  const Eigen::Vector3d t = (to.center - from.center) * from.inv_scale;
  const Eigen::Matrix3d M2 = r * M;
  const Eigen::Vector3d m2 = M * t + m;
  const double j2 = (t.dot(M * t) + 2 * m.dot(t) + c[9]) / r;
  core::Quadric out;
  out.c = {M2(0, 0), M2(0, 1), M2(0, 2), m2[0], M2(1, 1), M2(1, 2), m2[1], M2(2, 2), m2[2], j2};
  return out;
}

std::optional<QuadricFit> fit_feature(const FitSample& sample, const NormalClusters& clusters,
                                      const Vec3& center) {
  const int n = clusters.count;
  QuadricFit fit;
  fit.frame.center = center;
  fit.frame.inv_scale = 1.0 / sample_extent(sample, center);
  fit.kind = n == 2 ? core::CellKind::Edge : core::CellKind::Corner;
  fit.sheet_count = std::uint8_t(n);
  core::Quadric sheets[kMaxSheets];
  Vec3 centroids[kMaxSheets];  // in fit's local frame
  for (int k = 0; k < n; ++k) {
    FitSample group;
    for (std::size_t i = 0; i < sample.size(); ++i)
      if (clusters.label[i] == k) group.add(sample.points[i], sample.normals[i], sample.weights[i]);
    const WeightedMoments m = weighted_moments(group);
    const QuadricFit sheet = fit_bivariate(group, m.center, clusters.mean[k]);
    sheets[k] = reframe(sheet.quadric, sheet.frame, fit.frame);
    centroids[k] = fit.frame.to_local(m.center);
    for (double v : sheets[k].c)
      if (!std::isfinite(v)) return std::nullopt;
  }
  // convex[a][b]: the pair meets as a convex crease.
  bool convex[kMaxSheets][kMaxSheets] = {};
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b)
      convex[a][b] = convex[b][a] = convex_pair(sheets[a], sheets[b], centroids[a], centroids[b]);
  // F = outer(F_k, inner(the others)): sheet k meets every other one alike (outer's kind), and
  // the others meet each other alike (inner's). With one convexity throughout, any k will do.
  for (int k = 0; k < n; ++k) {
    int others[kMaxSheets - 1] = {}, m = 0;
    for (int a = 0; a < n; ++a)
      if (a != k) others[m++] = a;
    const bool outer_convex = convex[k][others[0]];
    const bool inner_convex = m > 1 ? convex[others[0]][others[1]] : outer_convex;
    bool outer_ok = true, inner_ok = true;
    for (int i = 0; i < m; ++i) {
      outer_ok &= convex[k][others[i]] == outer_convex;
      for (int j = i + 1; j < m; ++j) inner_ok &= convex[others[i]][others[j]] == inner_convex;
    }
    if (!outer_ok || !inner_ok) continue;
    fit.outer = outer_convex ? SheetOp::Max : SheetOp::Min;
    fit.inner = inner_convex ? SheetOp::Max : SheetOp::Min;
    fit.quadric = sheets[k];
    for (int i = 0; i < m; ++i) fit.sheet(i + 1) = sheets[others[i]];
    return fit;
  }
  return std::nullopt;
}

}  // namespace quadrics::reconstruction
