#pragma once
#include <array>
#include <cstddef>
#include <optional>
#include <span>
#include <vector>

#include "quadric_core/clipped_quadric.hpp"
#include "quadric_core/vecmath.hpp"

namespace quadrics::reconstruction {

// The points a cell's quadric is fitted to (its support, possibly subsampled), in model
// normalized coordinates, with unit normals and kernel weights theta(|c - p|).
struct FitSample {
  std::vector<Vec3> points;
  std::vector<Vec3> normals;
  std::vector<double> weights;

  std::size_t size() const { return points.size(); }
  void clear() { points.clear(), normals.clear(), weights.clear(); }
  void add(const Vec3& p, const Vec3& n, double w) {
    points.push_back(p), normals.push_back(n), weights.push_back(w);
  }
};

// The largest distance of a weighted sample point from `center` (1 when there is none): the
// length a fit's local frame is scaled by, so local coordinates are O(1) whatever the cell size.
double sample_extent(const FitSample& sample, const Vec3& center);

// Center of approximation c~ and weighted normal n~ (thesis eqs. 4.1, 4.2).
struct WeightedMoments {
  Vec3 center{0, 0, 0};
  Vec3 normal{0, 0, 1};  // unit; see weighted_moments() for the degenerate case
  double weight_sum = 0;
  double min_normal_cos = 1;  // cos of the largest angle between n~ and a weighted point normal
};
// Points with zero weight are ignored; if every weight is zero all points count equally. When
// the normals cancel out (|sum w n| ~ 0) n~ is the least-variance direction of the points
// (PCA), oriented along the majority of the normals, and min_normal_cos is -1 (a fold).
WeightedMoments weighted_moments(const FitSample& sample);

// A bivariate height field w = a u^2 + b uv + c v^2 + d u + e v + f over the plane through
// `origin` with normal axis_w, in coordinates scaled by 1/scale.
struct HeightField {
  Vec3 origin{0, 0, 0};
  Vec3 axis_u{1, 0, 0}, axis_v{0, 1, 0}, axis_w{0, 0, 1};
  double scale = 1;
  std::array<double, 6> coef{};  // a b c d e f
};

// A fit: frame, quadric and kind; the box is the cell's, set by whoever places the fit in it.
using QuadricFit = core::ClippedQuadric;

// Weighted least squares height field in the frame (u, v, w = normal) at `center`. Never fails:
// rank-deficient systems (collinear or coincident points, a single point) get the minimum-norm
// solution, which sets the undetermined curvature/slope terms to zero (a plane through one point).
// With `slopes`, the normals weigh in too: each normal within acos(0.2) of w asks for the slope
// -(n.u, n.v) / n.w at its point, beside the height of the point (weighted by w n.w^2, so slanted
// normals, whose slope is the least certain, count less). The two kinds of residual are
// weighed by the inverse of their mean squares in the heights-only fit: exact normals on a
// noisy cloud then fix the shape and the heights only the offset; noisy normals add little.
HeightField fit_height_field(const FitSample& sample, const Vec3& center, const Vec3& normal,
                             bool slopes = false);
// The height field as the implicit F = w - h(u, v), expanded into the 10-coefficient form in a
// frame centered at the height field's origin (so grad F points along +w, the normals' side).
reconstruction::QuadricFit bivariate_quadric(const HeightField& field);
reconstruction::QuadricFit fit_bivariate(const FitSample& sample, const Vec3& center,
                                         const Vec3& normal, bool slopes = false);

// MPU auxiliary point: a cell corner or center q with its estimated signed distance d.
struct AuxPoint {
  Vec3 q{0, 0, 0};
  double distance = 0;
};
// Estimates q's signed distance from its k nearest points: d = mean n_l . (q - p_l), or nothing
// when the signs disagree (q is too close to, or ambiguous with respect to, the surface).
std::optional<AuxPoint> make_aux_point(const Vec3& q, std::span<const Vec3> neighbour_points,
                                       std::span<const Vec3> neighbour_normals);
// Auxiliary points of a sample that is one sheet (no fold): 8 of its points spread over it, each
// moved by +offset and -offset along its normal, at those signed distances. No neighbour
// queries; the distances hold where offset is below the sheet's radii of curvature.
std::vector<AuxPoint> offset_aux_points(const FitSample& sample, double offset);

// General quadric in a frame centered at `center` and scaled by the sample's extent: the
// quadric c minimizing the shape energy
//   sum w F(p)^2 + lambda sum w |n x grad F(p)|^2
// per unit of agreement with the auxiliary points, sum_j d_j F(q_j) = 1, then scaled so grad F
// averages 1 along the normals. An exact quadric is recovered exactly. lambda is 1, or with
// `balance_normals` the ratio of the two residuals' mean squares in that fit where the
// normals' is the larger (points more accurate than their normals, as a mesh's face normals:
// at lambda 1 they pull the surface off the points), at least 1e-3. Balancing is for a
// surface the quadric can follow (a cell's one sheet): where it cannot (a torus in one cell),
// the residuals are its misfit, not the data's noise. Nothing without auxiliary points (the
// system would be homogeneous) or when the result is not finite.
std::optional<reconstruction::QuadricFit> fit_general(const FitSample& sample, const Vec3& center,
                                                      std::span<const AuxPoint> aux,
                                                      bool balance_normals = false);

}  // namespace quadrics::reconstruction
