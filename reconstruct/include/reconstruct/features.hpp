#pragma once
// Sharp features (MPU's edge and corner functions, Ohtake et al. 2003, section 4): where a
// cell's support holds points whose normals fall into two to four tight, well separated groups,
// one height field per group, combined by max (a convex crease: the insides' intersection) or
// min (a concave one: their union) into one ClippedQuadric of kind Edge or Corner.
#include <optional>
#include <vector>

#include "quadric_core/clipped_quadric.hpp"
#include "reconstruct/fit.hpp"

namespace quadrics::reconstruction {

// The sample's normals grouped by direction (k-means on the sphere from farthest-point seeds).
struct NormalClusters {
  int count = 0;
  std::vector<int> label;  // per sample point; -1 for points of zero weight
  Vec3 mean[core::kMaxSheets];
};

// Groups exist when the sample has normals more than `sharp_angle` (radians) apart: at most
// kMaxSheets groups, each of at least kMinClusterPoints weighted points, each group's normals
// within sharp_angle / 2 of its mean, and the means pairwise more than sharp_angle apart. A
// smooth surface's normals turn gradually and fail the second test; a surface folding over more
// than four directions in one support fails the first. Nothing otherwise.
std::optional<NormalClusters> cluster_normals(const FitSample& sample, double sharp_angle);
inline constexpr int kMinClusterPoints = 6;

// The feature function of the clusters: a bivariate fit per group, re-expressed in one frame at
// `center` (the cell's) and scaled so each sheet's gradient stays ~1 there, combined as the
// groups face each other (convex: max, concave: min; a corner with both nests them, MPU's mixed
// corner). Nothing when the groups' convexities fit no nesting F_0 op (F_1 op' ... ).
std::optional<QuadricFit> fit_feature(const FitSample& sample, const NormalClusters& clusters,
                                      const Vec3& center);

// The quadric `q` of frame `from`, as a function of frame `to`'s local coordinates, divided by
// to's scale over from's (so a signed distance in from's local units becomes one in to's).
core::Quadric reframe(const core::Quadric& q, const core::LocalFrame& from,
                      const core::LocalFrame& to);

}  // namespace quadrics::reconstruction
