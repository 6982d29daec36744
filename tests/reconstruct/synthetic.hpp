#pragma once
// Analytic test clouds with exact normals, generated in the tests (no dependence on the sampler).
#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>

#include "io/point_cloud.hpp"
#include "quadric_core/model.hpp"
#include "reconstruct/fit.hpp"

namespace quadrics::test {

inline void add_point(io::PointCloud& cloud, const Vec3& p, const Vec3& n) {
  const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  cloud.x.push_back(float(p[0])), cloud.y.push_back(float(p[1])), cloud.z.push_back(float(p[2]));
  cloud.nx.push_back(float(n[0] / len)), cloud.ny.push_back(float(n[1] / len));
  cloud.nz.push_back(float(n[2] / len));
}

// Uniform directions on the unit sphere.
inline Vec3 random_direction(std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  for (;;) {
    const Vec3 d{g(rng), g(rng), g(rng)};
    const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    if (len > 1e-9) return {d[0] / len, d[1] / len, d[2] / len};
  }
}

// Ellipsoid (x/a)^2 + (y/b)^2 + (z/c)^2 = 1 centered at `center`; a sphere when a = b = c.
struct Ellipsoid {
  Vec3 center{0, 0, 0};
  Vec3 axes{1, 1, 1};
  Vec3 point(const Vec3& d) const {
    return {center[0] + axes[0] * d[0], center[1] + axes[1] * d[1], center[2] + axes[2] * d[2]};
  }
  Vec3 normal(const Vec3& d) const { return {d[0] / axes[0], d[1] / axes[1], d[2] / axes[2]}; }
};

inline io::PointCloud sample_ellipsoid(const Ellipsoid& e, std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  io::PointCloud cloud;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 d = random_direction(rng);
    add_point(cloud, e.point(d), e.normal(d));
  }
  return cloud;
}

// Lateral surface of the cylinder x^2 + y^2 = r^2, |z| <= half_height.
inline io::PointCloud sample_cylinder(double r, double half_height, std::size_t n,
                                      std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> angle(0, 2 * std::numbers::pi),
      z(-half_height, half_height);
  io::PointCloud cloud;
  for (std::size_t i = 0; i < n; ++i) {
    const double a = angle(rng);
    add_point(cloud, {r * std::cos(a), r * std::sin(a), z(rng)}, {std::cos(a), std::sin(a), 0});
  }
  return cloud;
}

// Torus around the z axis with tube center radius R and tube radius r (uniform in angles; the
// density varies, which the reconstruction must cope with).
inline io::PointCloud sample_torus(double R, double r, std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> angle(0, 2 * std::numbers::pi);
  io::PointCloud cloud;
  for (std::size_t i = 0; i < n; ++i) {
    const double u = angle(rng), v = angle(rng);
    const Vec3 n3{std::cos(v) * std::cos(u), std::cos(v) * std::sin(u), std::sin(v)};
    add_point(
        cloud,
        {(R + r * std::cos(v)) * std::cos(u), (R + r * std::cos(v)) * std::sin(u), r * std::sin(v)},
        n3);
  }
  return cloud;
}

// Height field z = a x^2 + b xy + c y^2 + d x + e y + f over [-h, h]^2, normal (-dz/dx, -dz/dy, 1).
struct HeightPatch {
  std::array<double, 6> k{};
  double z(double x, double y) const {
    return k[0] * x * x + k[1] * x * y + k[2] * y * y + k[3] * x + k[4] * y + k[5];
  }
  Vec3 normal(double x, double y) const {
    return {-(2 * k[0] * x + k[1] * y + k[3]), -(k[1] * x + 2 * k[2] * y + k[4]), 1.0};
  }
};

inline io::PointCloud sample_patch(const HeightPatch& patch, double h, std::size_t n,
                                   std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-h, h);
  io::PointCloud cloud;
  for (std::size_t i = 0; i < n; ++i) {
    const double x = u(rng), y = u(rng);
    add_point(cloud, {x, y, patch.z(x, y)}, patch.normal(x, y));
  }
  return cloud;
}

// Input coordinates to the model's normalized frame (the model's own mapping).
inline Vec3 to_normalized(const core::Model& model, const Vec3& p) {
  return model.transform.to_normalized(p);
}

// Distance from p along the unit direction n to the zero set of the fit's F (p, n in the model's
// normalized frame, the fit's box ignored): the smallest |t| with F(p + t n) = 0, an upper bound
// of the Euclidean distance. Infinity if the line misses the zero set.
inline double distance_along(const reconstruction::QuadricFit& fit, const Vec3& p, const Vec3& n) {
  auto f = [&](double t) {
    return fit.eval(Vec3{p[0] + t * n[0], p[1] + t * n[1], p[2] + t * n[2]});
  };
  const double h = 0.01;
  const double f0 = f(0), fp = f(h), fm = f(-h);
  const double A = (fp + fm - 2 * f0) / (2 * h * h), B = (fp - fm) / (2 * h), C = f0;
  if (C == 0) return 0;
  if (std::abs(A) < 1e-14 * (std::abs(B) + std::abs(C))) return B != 0 ? std::abs(C / B) : INFINITY;
  const double D = B * B - 4 * A * C;
  if (D < 0) return INFINITY;
  const double root = -0.5 * (B + std::copysign(std::sqrt(D), B));
  double best = INFINITY;
  if (root != 0) best = std::min(std::abs(root / A), std::abs(C / root));
  return best;
}

}  // namespace quadrics::test
