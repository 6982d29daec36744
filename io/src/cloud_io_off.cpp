#include <array>
#include <cmath>

#include "cloud_io_finalize.hpp"
#include "io/cloud_io.hpp"
#include "io/triangle_mesh.hpp"

namespace quadrics::io {
namespace {

// Sum over the incident triangles of their cross products: normals weighted by area.
std::vector<Vec3> area_weighted_normals(const TriangleMesh& mesh) {
  std::vector<Vec3> normals(mesh.vertices.size(), {0, 0, 0});
  for (const auto& t : mesh.triangles) {
    const auto& a = mesh.vertices[t[0]];
    const auto& b = mesh.vertices[t[1]];
    const auto& c = mesh.vertices[t[2]];
    const double u[3] = {double(b[0]) - a[0], double(b[1]) - a[1], double(b[2]) - a[2]};
    const double v[3] = {double(c[0]) - a[0], double(c[1]) - a[1], double(c[2]) - a[2]};
    const double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2],
                         u[0] * v[1] - u[1] * v[0]};
    for (std::uint32_t i : t)
      for (int k = 0; k < 3; ++k) normals[i][k] += n[k];
  }
  return normals;
}

}  // namespace

PointCloud parse_off_cloud(std::string_view text, const std::string& name,
                           CloudReadReport* report) {
  const TriangleMesh mesh = parse_mesh(text, MeshFormat::off, name);
  const std::size_t n = mesh.vertices.size();
  PointCloud cloud;
  cloud.reserve(n, !mesh.triangles.empty() || !mesh.normals.empty());
  for (const auto& v : mesh.vertices) {
    cloud.x.push_back(v[0]);
    cloud.y.push_back(v[1]);
    cloud.z.push_back(v[2]);
  }
  if (!mesh.triangles.empty()) {
    for (const auto& normal : area_weighted_normals(mesh)) {
      // Scale before narrowing so tiny meshes keep their normals in float range.
      const double length =
          std::sqrt(normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2]);
      const double s = length > 0 ? 1.0 / length : 0.0;
      cloud.nx.push_back(static_cast<float>(normal[0] * s));
      cloud.ny.push_back(static_cast<float>(normal[1] * s));
      cloud.nz.push_back(static_cast<float>(normal[2] * s));
    }
  } else if (!mesh.normals.empty()) {
    for (const auto& normal : mesh.normals) {
      cloud.nx.push_back(normal[0]);
      cloud.ny.push_back(normal[1]);
      cloud.nz.push_back(normal[2]);
    }
  }
  detail::finalize_cloud(cloud, name, report);
  return cloud;
}

}  // namespace quadrics::io
