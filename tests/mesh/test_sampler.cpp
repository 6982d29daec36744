// The mesh sampler: counts, points on the mesh, exact face normals, area uniformity, noise,
// determinism (per seed, whatever the thread count).
#include <tbb/global_control.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <limits>

#include "io/triangle_mesh.hpp"
#include "mesh/sampler.hpp"
#include "test_support/io_util.hpp"

namespace quadrics {
namespace {

using Eigen::Vector3d;

Vector3d vec(const std::array<float, 3>& a) { return {a[0], a[1], a[2]}; }

// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection 5.1.5).
Vector3d closest_on_triangle(const Vector3d& p, const Vector3d& a, const Vector3d& b,
                             const Vector3d& c) {
  const Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
  const Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

// An irregular closed-ish mesh: an octahedron with uneven radii, plus a degenerate triangle
// (collinear points) far away that must never receive a sample.
io::TriangleMesh test_mesh() {
  io::TriangleMesh m;
  m.vertices = {{2, 0, 0},  {-1, 0, 0},   {0, 1.5f, 0}, {0, -0.5f, 0}, {0, 0, 3},
                {0, 0, -1}, {10, 10, 10}, {11, 11, 11}, {12, 12, 12}};
  m.triangles = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5},
                 {1, 2, 5}, {3, 1, 5}, {0, 3, 5}, {6, 7, 8}, {6, 6, 6}};
  return m;
}

Vector3d face_normal(const io::TriangleMesh& m, std::size_t t) {
  const auto& tri = m.triangles[t];
  const Vector3d n = (vec(m.vertices[tri[1]]) - vec(m.vertices[tri[0]]))
                         .cross(vec(m.vertices[tri[2]]) - vec(m.vertices[tri[0]]));
  return n.norm() > 0 ? Vector3d(n.normalized()) : Vector3d::Zero();
}

TEST(Sampler, PointsLieOnTheirFacesWithExactNormals) {
  const io::TriangleMesh mesh = test_mesh();
  mesh::SampleStats stats;
  const io::PointCloud cloud = sample_mesh(mesh, {.count = 20000, .noise = 0, .seed = 7}, &stats);
  ASSERT_EQ(cloud.size(), 20000u);
  ASSERT_TRUE(cloud.has_normals());
  EXPECT_EQ(stats.degenerate_triangles, 2u);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Vector3d p(cloud.x[i], cloud.y[i], cloud.z[i]);
    const Vector3d n(cloud.nx[i], cloud.ny[i], cloud.nz[i]);
    ASSERT_NEAR(n.norm(), 1.0, 1e-6);
    // Some non-degenerate face holds the point and has exactly this normal.
    bool found = false;
    for (std::size_t t = 0; t < 8 && !found; ++t) {
      const auto& tri = mesh.triangles[t];
      const Vector3d q = closest_on_triangle(
          p, vec(mesh.vertices[tri[0]]), vec(mesh.vertices[tri[1]]), vec(mesh.vertices[tri[2]]));
      found = (q - p).norm() < 1e-6 && (face_normal(mesh, t) - n).norm() < 1e-6;
    }
    ASSERT_TRUE(found) << "sample " << i << " is on no face with its normal";
  }
}

TEST(Sampler, AreaUniform) {
  // Two triangles with areas 1 and 3: a quarter of the samples on the first.
  io::TriangleMesh m;
  m.vertices = {{0, 0, 0}, {2, 0, 0}, {0, 1, 0}, {0, 0, 5}, {6, 0, 5}, {0, 1, 5}};
  m.triangles = {{0, 1, 2}, {3, 4, 5}};
  const std::size_t n = 40000;
  const io::PointCloud c = mesh::sample_mesh(m, {.count = n, .noise = 0, .seed = 3});
  std::size_t first = 0, left_half = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (c.z[i] < 2.5f) {
      ++first;
      // Uniform inside the triangle: the region x < 1 (of legs 2 and 1) holds 3/4 of its area.
      if (c.x[i] < 1.0f) ++left_half;
    }
  }
  const double sd = std::sqrt(n * 0.25 * 0.75);
  EXPECT_NEAR(static_cast<double>(first), 0.25 * n, 5 * sd);
  EXPECT_NEAR(static_cast<double>(left_half) / first, 0.75, 5 * std::sqrt(0.75 * 0.25 / first));
}

TEST(Sampler, DeterministicPerSeedWhateverTheThreadCount) {
  const io::TriangleMesh mesh = test_mesh();
  const mesh::SampleOptions options{.count = 50000, .noise = 0.01, .seed = 42};
  const io::PointCloud a = sample_mesh(mesh, options);
  io::PointCloud b;
  {
    tbb::global_control one_thread(tbb::global_control::max_allowed_parallelism, 1);
    b = mesh::sample_mesh(mesh, options);
  }
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.y, b.y);
  EXPECT_EQ(a.z, b.z);
  EXPECT_EQ(a.nx, b.nx);
  mesh::SampleOptions other = options;
  other.seed = 43;
  const io::PointCloud c = sample_mesh(mesh, other);
  std::size_t same = 0;
  for (std::size_t i = 0; i < a.size(); ++i) same += a.x[i] == c.x[i];
  EXPECT_LT(same, a.size() / 100);
}

TEST(Sampler, NoiseMovesAlongTheNormalWithTheRequestedSigma) {
  const io::TriangleMesh mesh = test_mesh();
  mesh::SampleStats stats;
  const std::size_t n = 40000;
  const io::PointCloud clean = sample_mesh(mesh, {.count = n, .noise = 0, .seed = 5}, &stats);
  const io::PointCloud noisy = mesh::sample_mesh(mesh, {.count = n, .noise = 0.002, .seed = 5});
  const double sigma = 0.002 * stats.diagonal;
  EXPECT_NEAR(stats.diagonal, Vector3d(13, 12.5, 13).norm(), 1e-9);  // box (-1,-0.5,-1)..(12,12,12)
  double sum = 0, sum2 = 0, tangential = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Vector3d d(double(noisy.x[i]) - clean.x[i], double(noisy.y[i]) - clean.y[i],
                     double(noisy.z[i]) - clean.z[i]);
    const Vector3d normal(clean.nx[i], clean.ny[i], clean.nz[i]);
    EXPECT_EQ(noisy.nx[i], clean.nx[i]);
    const double along = d.dot(normal);
    sum += along, sum2 += along * along;
    tangential = std::max(tangential, (d - along * normal).norm());
  }
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 5 * sigma / std::sqrt(double(n)));
  EXPECT_NEAR(sd, sigma, 0.03 * sigma);
  EXPECT_LT(tangential, 1e-5);  // float rounding only
}

TEST(Sampler, SamplesTheBunny) {
  const auto path = std::filesystem::path(QUADRICS_DATA_DIR) / "meshes" / "bunny00.off";
  const io::TriangleMesh mesh = io::read_mesh(path);
  mesh::SampleStats stats;
  const io::PointCloud c = sample_mesh(mesh, {.count = 10000, .noise = 0, .seed = 1}, &stats);
  EXPECT_EQ(c.size(), 10000u);
  EXPECT_GT(stats.area, 0);
  std::array<float, 3> lo, hi;
  lo.fill(std::numeric_limits<float>::infinity()), hi.fill(-std::numeric_limits<float>::infinity());
  for (const auto& v : mesh.vertices)
    for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], v[k]), hi[k] = std::max(hi[k], v[k]);
  for (std::size_t i = 0; i < c.size(); ++i) {
    ASSERT_GE(c.x[i], lo[0]);
    ASSERT_LE(c.x[i], hi[0]);
    ASSERT_NEAR(std::sqrt(c.nx[i] * c.nx[i] + c.ny[i] * c.ny[i] + c.nz[i] * c.nz[i]), 1.0f, 1e-6f);
  }
}

TEST(SamplerErrors, BadMeshesAndOptions) {
  const io::TriangleMesh mesh = test_mesh();
  EXPECT_ERROR_CONTAINS(mesh::sample_mesh(mesh, {.count = 0}), "sample count must be positive");
  EXPECT_ERROR_CONTAINS(mesh::sample_mesh(mesh, {.count = 1, .noise = -1}), "noise");
  EXPECT_ERROR_CONTAINS(mesh::sample_mesh(mesh, {.count = 1, .noise = std::nan("")}), "noise");
  io::TriangleMesh empty;
  empty.vertices = {{0, 0, 0}};
  EXPECT_ERROR_CONTAINS(mesh::sample_mesh(empty, {.count = 10}), "no triangles");
  io::TriangleMesh flat;
  flat.vertices = {{0, 0, 0}, {1, 1, 1}, {2, 2, 2}};
  flat.triangles = {{0, 1, 2}, {0, 0, 1}};
  EXPECT_ERROR_CONTAINS(mesh::sample_mesh(flat, {.count = 10}),
                        "no area (2 triangles, all degenerate)");
  flat.triangles = {{0, 1, 3}};
  EXPECT_ERROR_CONTAINS(mesh::sample_mesh(flat, {.count = 10}), "out-of-range vertex index");
}

}  // namespace
}  // namespace quadrics
