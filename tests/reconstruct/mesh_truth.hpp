#pragma once
// Smooth "true" normals for samples of a faceted mesh: the area-weighted vertex normals,
// interpolated at the closest point of the closest triangle. On a coarse mesh (armadillo.off:
// 52k faces, adjacent faces 11 degrees apart on average) a sample's face normal is not the
// normal of the surface the mesh stands for; this is.
#include <cmath>
#include <vector>

#include <tbb/parallel_for.h>
#include <Eigen/Dense>
#include "io/triangle_mesh.hpp"
#include "reconstruct/spatial_index.hpp"
namespace quadrics {
// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection 5.1.5), as
// barycentrics.
inline Eigen::Vector3d closest_barycentric(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                           const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return {1, 0, 0};
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return {0, 1, 0};
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double v = d1 / (d1 - d3);
    return {1 - v, v, 0};
  }
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return {0, 0, 1};
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double w = d2 / (d2 - d6);
    return {1 - w, 0, w};
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return {0, 1 - w, w};
  }
  const double denom = 1.0 / (va + vb + vc);
  const double v = vb * denom, w = vc * denom;
  return {1 - v - w, v, w};
}

inline std::vector<Eigen::Vector3d> smooth_normals(const io::TriangleMesh& mesh,
                                                   const io::PointCloud& samples) {
  auto vtx = [&](std::uint32_t i) {
    return Eigen::Vector3d(mesh.vertices[i][0], mesh.vertices[i][1], mesh.vertices[i][2]);
  };
  std::vector<Eigen::Vector3d> vn(mesh.vertices.size(), Eigen::Vector3d::Zero());
  io::PointCloud centroids;
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d a = vtx(t[0]), b = vtx(t[1]), c = vtx(t[2]);
    const Eigen::Vector3d n = (b - a).cross(c - a);  // area-weighted
    for (auto v : t) vn[v] += n;
    const Eigen::Vector3d m = (a + b + c) / 3.0;
    centroids.x.push_back(float(m.x())), centroids.y.push_back(float(m.y())),
        centroids.z.push_back(float(m.z()));
  }
  for (auto& n : vn) n.normalize();
  const reconstruction::PointIndex index(centroids);
  std::vector<Eigen::Vector3d> out(samples.size());
  tbb::parallel_for(std::size_t{0}, samples.size(), [&](std::size_t i) {
    std::vector<std::uint32_t> ids;
    std::vector<float> d2;
    const Eigen::Vector3d p(samples.x[i], samples.y[i], samples.z[i]);
    index.nearest(samples.point(i), 24, ids, d2);
    double best = HUGE_VAL;
    Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
    for (auto f : ids) {
      const auto& t = mesh.triangles[f];
      const Eigen::Vector3d a = vtx(t[0]), b = vtx(t[1]), c = vtx(t[2]);
      const Eigen::Vector3d bc = closest_barycentric(p, a, b, c);
      const double d = (bc[0] * a + bc[1] * b + bc[2] * c - p).squaredNorm();
      if (d < best)
        best = d, normal = (bc[0] * vn[t[0]] + bc[1] * vn[t[1]] + bc[2] * vn[t[2]]).normalized();
    }
    out[i] = normal;
  });
  return out;
}
}  // namespace quadrics
