#include "reconstruct/fit.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <optional>

namespace quadrics::reconstruction {
namespace {

using Eigen::Vector3d;

// A's lower triangle += weight x x^T. Written out: Eigen's rankUpdate on these fixed sizes took
// most of the normal equations' time (a tenth of a fine reconstruction).
template <int N, class Vector>
void add_outer_lower(Eigen::Matrix<double, N, N>& A, const Vector& x, double weight) {
  for (int i = 0; i < N; ++i) {
    const double wx = weight * x[i];
    for (int j = 0; j <= i; ++j) A(i, j) += wx * x[j];
  }
}

// Minimum-norm least-squares solution of the symmetric positive semi-definite system A x = b:
// eigen-directions with eigenvalues below a relative tolerance are dropped, so rank-deficient
// systems (degenerate point sets) give finite, well-defined coefficients instead of NaN.
template <int N>
Eigen::Matrix<double, N, 1> solve_pseudo_inverse(const Eigen::Matrix<double, N, N>& A,
                                                 const Eigen::Matrix<double, N, 1>& b) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, N, N>> eig(A);
  Eigen::Matrix<double, N, 1> x = Eigen::Matrix<double, N, 1>::Zero();
  if (eig.info() != Eigen::Success) return x;
  const auto& values = eig.eigenvalues();
  const double largest = values.cwiseAbs().maxCoeff();
  if (!(largest > 0) || !std::isfinite(largest)) return x;
  const double tolerance = largest * 1e-12;
  const auto& vectors = eig.eigenvectors();
  for (int k = 0; k < N; ++k) {
    if (values[k] <= tolerance) continue;
    x += vectors.col(k) * (vectors.col(k).dot(b) / values[k]);
  }
  return x;
}

// The coefficients of x^T M x + L . x + k in the Quadric layout.
core::Quadric quadric_from_parts(const Eigen::Matrix3d& M, const Vector3d& L, double k) {
  core::Quadric q;
  q.c = {M(0, 0), M(0, 1),     M(0, 2), 0.5 * L.x(), M(1, 1),
         M(1, 2), 0.5 * L.y(), M(2, 2), 0.5 * L.z(), k};
  return q;
}

// Flips F so that grad F points along the sample normals on (weighted) average: the renderer
// and the inside/outside convention rely on grad F pointing outward.
void orient_outward(reconstruction::QuadricFit& fit, const FitSample& sample) {
  double alignment = 0;
  for (std::size_t i = 0; i < sample.size(); ++i) {
    const Vec3 g = fit.gradient(sample.points[i]);
    const double len = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
    if (!(len > 0)) continue;
    const Vec3& n = sample.normals[i];
    alignment += sample.weights[i] * (g[0] * n[0] + g[1] * n[1] + g[2] * n[2]) / len;
  }
  if (alignment < 0)
    for (double& c : fit.quadric.c) c = -c;
}

bool all_finite(const core::Quadric& q) {
  return std::all_of(q.c.begin(), q.c.end(), [](double c) { return std::isfinite(c); });
}

// Orthonormal right-handed (u, v, w) with the given w. u is built from the coordinate axis
// least aligned with w, so the frame is well conditioned and deterministic.
void tangent_frame(const Vector3d& w, Vector3d& u, Vector3d& v) {
  int axis = 0;
  for (int i = 1; i < 3; ++i)
    if (std::abs(w[i]) < std::abs(w[axis])) axis = i;
  Vector3d helper = Vector3d::Zero();
  helper[axis] = 1;
  u = (helper - helper.dot(w) * w).normalized();
  v = w.cross(u);
}

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

// A height field's slope rows (fit_height_field) need the normal this close to its axis: the
// slope of a normal near the tangent plane is unbounded.
constexpr double kMinSlopeCos = 0.2;
// The slope rows' weight against the height rows is at most this (in the frame's units): the
// offset, which only the heights fix, stays well conditioned beside exact normals.
constexpr double kMaxSlopeWeight = 100;
// The least weight fit_general gives the normals' residual against the points' when balancing.
// A 1024-facet cylinder's face normals (up to 1.5e-3 rad off the round surface's) with the
// weight fixed at 1e-2 left the side's sheets 1.2e-5 of the diagonal from the truth at most;
// at 1e-3, 1.4e-6 (the facets' own deviation).
constexpr double kMinNormalWeight = 1e-3;

constexpr double kRegularization = 1e-14;  // of the trace, for constrained_minimum

using Vector10d = Eigen::Matrix<double, 10, 1>;
using Matrix10d = Eigen::Matrix<double, 10, 10>;

// Among the quadrics c, the one minimizing the shape energy c^T A c per unit of agreement with
// the auxiliary points' signed distances, min c^T A c subject to agreement . c = 1, that is
// c = A^-1 agreement / (agreement . A^-1 agreement). Unlike adding (F(q_j) - d_j)^2 to the
// energy, this does not trade the points' fit for matching the corners' distances, which a
// quadric's algebraic distance cannot do exactly: an exact quadric (A's null vector) is
// recovered exactly. A is regularized by 1e-14 of its trace, which a null vector's component
// then dominates. Factored by LDLT: the eigen-decomposition it replaces took 4% of a clean
// bunny's reconstruction.
std::optional<Vector10d> constrained_minimum(const Matrix10d& A, const Vector10d& agreement) {
  const double trace = A.trace();
  if (!(trace > 0) || !std::isfinite(trace)) return std::nullopt;
  const Eigen::LDLT<Matrix10d> factors(A + Matrix10d::Identity() * (kRegularization * trace));
  if (factors.info() != Eigen::Success) return std::nullopt;
  const Vector10d x = factors.solve(agreement);
  const double denominator = agreement.dot(x);
  if (!(denominator > 0) || !std::isfinite(denominator)) return std::nullopt;
  return Vector10d(x / denominator);
}

}  // namespace

double sample_extent(const FitSample& sample, const Vec3& center) {
  double extent2 = 0;
  for (std::size_t i = 0; i < sample.size(); ++i) {
    if (!(sample.weights[i] > 0)) continue;
    const Vec3& p = sample.points[i];
    const double dx = p[0] - center[0], dy = p[1] - center[1], dz = p[2] - center[2];
    extent2 = std::max(extent2, dx * dx + dy * dy + dz * dz);
  }
  const double extent = std::sqrt(extent2);
  return extent > 0 ? extent : 1.0;
}

WeightedMoments weighted_moments(const FitSample& sample) {
  WeightedMoments m;
  double weight_sum = 0;
  for (double w : sample.weights) weight_sum += w > 0 ? w : 0;
  const bool uniform = !(weight_sum > 0);
  auto weight = [&](std::size_t i) { return uniform ? 1.0 : std::max(sample.weights[i], 0.0); };
  Vector3d center = Vector3d::Zero(), normal = Vector3d::Zero();
  double total = 0;
  for (std::size_t i = 0; i < sample.size(); ++i) {
    const double w = weight(i);
    center += w * sample.points[i];
    normal += w * sample.normals[i];
    total += w;
  }
  if (!(total > 0)) return m;
  center /= total;
  m.center = Vec3(center);
  m.weight_sum = total;
  const double length = normal.norm();
  if (length > 1e-9 * total) {
    normal /= length;
    double min_cos = 1;
    for (std::size_t i = 0; i < sample.size(); ++i)
      if (weight(i) > 0) min_cos = std::min(min_cos, normal.dot(sample.normals[i]));
    m.normal = Vec3(normal);
    m.min_normal_cos = min_cos;
    return m;
  }
  // The normals cancel out: take the points' least-variance direction as the plane normal.
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  Vector3d normal_sum = Vector3d::Zero();
  for (std::size_t i = 0; i < sample.size(); ++i) {
    const Vector3d d = sample.points[i] - center;
    covariance += weight(i) * d * d.transpose();
    normal_sum += weight(i) * sample.normals[i];
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(covariance);
  Vector3d pca = eig.eigenvectors().col(0);
  if (!pca.allFinite() || pca.norm() == 0) pca = Vector3d::UnitZ();
  if (pca.dot(normal_sum) < 0) pca = -pca;
  m.normal = Vec3(pca.normalized());
  m.min_normal_cos = -1;
  return m;
}

HeightField fit_height_field(const FitSample& sample, const Vec3& center, const Vec3& normal,
                             bool slopes) {
  HeightField field;
  field.origin = center;
  Vector3d w = normal;
  if (!(w.norm() > 0) || !w.allFinite()) w = Vector3d::UnitZ();
  w.normalize();
  Vector3d u, v;
  tangent_frame(w, u, v);
  field.axis_u = Vec3(u), field.axis_v = Vec3(v), field.axis_w = Vec3(w);
  field.scale = sample_extent(sample, center);
  const double inv_scale = 1.0 / field.scale;

  // Each kind of row: its normal equations A x = b and the weighted sums that give its
  // residual's mean square for any x, (x^T A x - 2 x^T b + target_squares) / weight_sum.
  struct Rows {
    Matrix6d A = Matrix6d::Zero();
    Vector6d b = Vector6d::Zero();
    double target_squares = 0, weight_sum = 0;
    void add(const Vector6d& row, double target, double weight) {
      add_outer_lower<6>(A, row, weight);
      b += weight * target * row;
      target_squares += weight * target * target;
      weight_sum += weight;
    }
    double mean_square(const Vector6d& x) const {
      return std::max(0.0, (x.dot(A * x) - 2 * x.dot(b) + target_squares) / weight_sum);
    }
  };
  Rows heights, slope_rows;
  const Vector3d c = center;
  for (std::size_t i = 0; i < sample.size(); ++i) {
    const double weight = sample.weights[i];
    if (!(weight > 0)) continue;
    const Vector3d d = (sample.points[i] - c) * inv_scale;
    const double pu = d.dot(u), pv = d.dot(v), pw = d.dot(w);
    heights.add(Vector6d{pu * pu, pu * pv, pv * pv, pu, pv, 1.0}, pw, weight);
    const Vector3d& n = sample.normals[i];
    const double nw = n.dot(w);
    if (!slopes || !(nw > kMinSlopeCos)) continue;
    // d h / d u and d h / d v of the basis at the point.
    slope_rows.add(Vector6d{2 * pu, pv, 0, 1, 0, 0}, -n.dot(u) / nw, weight * nw * nw);
    slope_rows.add(Vector6d{0, pu, 2 * pv, 0, 1, 0}, -n.dot(v) / nw, weight * nw * nw);
  }
  heights.A = heights.A.selfadjointView<Eigen::Lower>();
  Vector6d x = solve_pseudo_inverse<6>(heights.A, heights.b);
  if (slope_rows.weight_sum > 0 && heights.weight_sum > 0) {
    slope_rows.A = slope_rows.A.selfadjointView<Eigen::Lower>();
    const double slope_error = slope_rows.mean_square(x);
    const double ratio = slope_error > 0 ? heights.mean_square(x) / slope_error : kMaxSlopeWeight;
    const double mu = std::min(ratio, kMaxSlopeWeight);
    x = solve_pseudo_inverse<6>(heights.A + mu * slope_rows.A, heights.b + mu * slope_rows.b);
  }
  for (int k = 0; k < 6; ++k) field.coef[std::size_t(k)] = std::isfinite(x[k]) ? x[k] : 0.0;
  return field;
}

reconstruction::QuadricFit bivariate_quadric(const HeightField& field) {
  const Vector3d u = field.axis_u, v = field.axis_v, w = field.axis_w;
  const auto& k = field.coef;
  // F(x) = w.x - (a (u.x)^2 + b (u.x)(v.x) + c (v.x)^2 + d u.x + e v.x + f)
  const Eigen::Matrix3d M =
      -(k[0] * u * u.transpose() + 0.5 * k[1] * (u * v.transpose() + v * u.transpose()) +
        k[2] * v * v.transpose());
  const Vector3d L = w - k[3] * u - k[4] * v;
  QuadricFit fit;
  fit.frame.center = field.origin;
  fit.frame.inv_scale = 1.0 / field.scale;
  fit.quadric = quadric_from_parts(M, L, -k[5]);
  fit.kind = core::CellKind::Bivariate;
  return fit;
}

reconstruction::QuadricFit fit_bivariate(const FitSample& sample, const Vec3& center,
                                         const Vec3& normal, bool slopes) {
  QuadricFit fit = bivariate_quadric(fit_height_field(sample, center, normal, slopes));
  orient_outward(fit, sample);
  return fit;
}

std::optional<AuxPoint> make_aux_point(const Vec3& q, std::span<const Vec3> neighbour_points,
                                       std::span<const Vec3> neighbour_normals) {
  if (neighbour_points.empty()) return std::nullopt;
  double sum = 0;
  int positive = 0, negative = 0;
  for (std::size_t l = 0; l < neighbour_points.size(); ++l) {
    const Vec3& p = neighbour_points[l];
    const Vec3& n = neighbour_normals[l];
    const double d = n[0] * (q[0] - p[0]) + n[1] * (q[1] - p[1]) + n[2] * (q[2] - p[2]);
    positive += d > 0;
    negative += d < 0;
    sum += d;
  }
  const int count = int(neighbour_points.size());
  if (positive != count && negative != count) return std::nullopt;
  return AuxPoint{q, sum / count};
}

std::vector<AuxPoint> offset_aux_points(const FitSample& sample, double offset) {
  constexpr std::size_t kSpread = 8;
  std::vector<AuxPoint> aux;
  if (sample.size() == 0) return aux;
  for (std::size_t j = 0; j < kSpread; ++j) {
    const std::size_t i = j * sample.size() / kSpread;
    aux.push_back({sample.points[i] + offset * sample.normals[i], offset});
    aux.push_back({sample.points[i] - offset * sample.normals[i], -offset});
  }
  return aux;
}

std::optional<reconstruction::QuadricFit> fit_general(const FitSample& sample, const Vec3& center,
                                                      std::span<const AuxPoint> aux,
                                                      bool balance_normals) {
  if (aux.empty()) return std::nullopt;
  const double scale = sample_extent(sample, center);
  const double inv_scale = 1.0 / scale;
  auto local = [&](const Vec3& p) {
    return Vector3d{(p[0] - center[0]) * inv_scale, (p[1] - center[1]) * inv_scale,
                    (p[2] - center[2]) * inv_scale};
  };
  auto basis = [](const Vector3d& x) {
    Vector10d phi;
    phi << x.x() * x.x(), 2 * x.x() * x.y(), 2 * x.x() * x.z(), 2 * x.x(), x.y() * x.y(),
        2 * x.y() * x.z(), 2 * x.y(), x.z() * x.z(), 2 * x.z(), 1.0;
    return phi;
  };
  // grad F = 2 (R_0 h, R_1 h, R_2 h) with h = (x, y, z, 1): row k of the gradient takes the
  // four coefficients kGradientRows[k] of c.
  static constexpr int kGradientRows[3][4] = {{0, 1, 2, 3}, {1, 4, 5, 6}, {2, 5, 7, 8}};
  // Shape energies: sum w F(p)^2 (the zero set through the points) and sum w |n x grad F(p)|^2
  // (the gradient along their normals), each homogeneous and zero for an exact quadric whatever
  // its scale. The second is sum w (|n|^2 |grad F|^2 - (n . grad F)^2): |grad F|^2 needs only
  // the points' second moments (h h^T), and n . grad F = c . g with g linear in p. (|n|^2, not
  // 1: a float normal's length is 1 only to 1e-7, far more than an exact fit's residual.)
  Matrix10d on_points = Matrix10d::Zero(), along_normals = Matrix10d::Zero();
  Eigen::Matrix4d moments = Eigen::Matrix4d::Zero();  // sum w |n|^2 h h^T, lower triangle
  Vector10d normal_derivative = Vector10d::Zero();    // sum w g: sum w n . grad F as c . it
  double weight_sum = 0;
  for (std::size_t i = 0; i < sample.size(); ++i) {
    const double weight = sample.weights[i];
    if (!(weight > 0)) continue;
    const Vector3d x = local(sample.points[i]);
    const Vector3d n = sample.normals[i];
    const Eigen::Vector4d h(x.x(), x.y(), x.z(), 1.0);
    Vector10d g = Vector10d::Zero();
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 4; ++a) g[kGradientRows[k][a]] += 2 * h[a] * n[k];
    add_outer_lower<10>(on_points, basis(x), weight);
    add_outer_lower<10>(along_normals, g, -weight);
    add_outer_lower<4>(moments, h, weight * n.squaredNorm());
    normal_derivative += weight * g;
    weight_sum += weight;
  }
  moments = moments.selfadjointView<Eigen::Lower>();
  for (int k = 0; k < 3; ++k)
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b) {
        const int i = kGradientRows[k][a], j = kGradientRows[k][b];
        if (j <= i) along_normals(i, j) += 4 * moments(a, b);
      }
  if (!(weight_sum > 0)) return std::nullopt;
  on_points = on_points.selfadjointView<Eigen::Lower>();
  along_normals = along_normals.selfadjointView<Eigen::Lower>();
  on_points /= weight_sum, along_normals /= weight_sum;
  normal_derivative /= weight_sum;
  // MPU's auxiliary points fix the sign and rule out the zero function (see constrained_minimum).
  Vector10d agreement = Vector10d::Zero();
  for (const AuxPoint& a : aux) agreement += (a.distance * inv_scale) * basis(local(a.q));
  std::optional<Vector10d> solved = constrained_minimum(on_points + along_normals, agreement);
  if (!solved) return std::nullopt;
  // The two energies at one to one trust a normal's angle as much as a point's distance in units
  // of the support's extent. Where the points are the more accurate (a clean scan; a mesh's
  // face normals, constant across each facet), the normals' residual outweighs the points' and
  // pulls the surface off them: weigh the normals by the ratio of the two mean squares of that
  // first fit (never up: a noisy cloud keeps the normals' full weight), and fit again.
  const double points_residual = solved->dot(on_points * *solved);
  const double normals_residual = solved->dot(along_normals * *solved);
  if (balance_normals && normals_residual > points_residual && normals_residual > 0) {
    const double weight = std::max(kMinNormalWeight, points_residual / normals_residual);
    solved = constrained_minimum(on_points + weight * along_normals, agreement);
    if (!solved) return std::nullopt;
  }
  Vector10d x = *solved;
  // Scale F so its mean normal derivative on the points is 1 (F ~ signed distance near the
  // surface, in model units after the frame's scaling); a negative mean (normals and auxiliary
  // distances disagree) flips F so grad F points outward, along the normals.
  const double mean_derivative = normal_derivative.dot(x);
  if (std::abs(mean_derivative) > 0 && std::isfinite(mean_derivative)) x /= mean_derivative;
  reconstruction::QuadricFit fit;
  fit.frame.center = center;
  fit.frame.inv_scale = inv_scale;
  for (int k = 0; k < 10; ++k) fit.quadric.c[std::size_t(k)] = x[k];
  fit.kind = core::CellKind::General;
  if (!all_finite(fit.quadric) ||
      std::all_of(fit.quadric.c.begin(), fit.quadric.c.end(), [](double c) { return c == 0; }))
    return std::nullopt;
  return fit;
}

}  // namespace quadrics::reconstruction
