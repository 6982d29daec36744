#include <stdexcept>

#include "cloud_io_finalize.hpp"
#include "io/cloud_io.hpp"
#include "io/ply.hpp"
#include "util/error.hpp"

namespace quadrics::io {

// The vertex element's x y z and, when all three are there, nx ny nz (or normal_x ...).
// Faces and any other element or property are skipped.
PointCloud parse_ply_cloud(std::string_view bytes, const std::string& name,
                           CloudReadReport* report) {
  const ply::Header header = ply::parse_ply_header(bytes, name);
  const ply::ElementRequest request{
      "vertex",
      {{"x"}, {"y"}, {"z"}, {"nx", "normal_x"}, {"ny", "normal_y"}, {"nz", "normal_z"}},
      {}};
  std::vector<ply::ElementData> data = ply::read_ply(bytes, header, std::span(&request, 1), name);
  ply::ElementData& vertex = data[0];
  if (!vertex.present) quadrics::fail(name, "no 'vertex' element");
  static constexpr const char* kNames[] = {"x", "y", "z", "nx", "ny", "nz"};
  for (int a = 0; a < 3; ++a)
    if (!vertex.has_scalar[a])
      quadrics::fail(name, std::string("no '") + kNames[a] + "' property in element 'vertex'");
  const int normal_components = vertex.has_scalar[3] + vertex.has_scalar[4] + vertex.has_scalar[5];
  if (normal_components != 0 && normal_components != 3)
    quadrics::fail(name, "element 'vertex' has only " + std::to_string(normal_components) +
                             " of the 3 normal components");
  PointCloud cloud;
  cloud.x = std::move(vertex.scalars[0]);
  cloud.y = std::move(vertex.scalars[1]);
  cloud.z = std::move(vertex.scalars[2]);
  if (normal_components == 3) {
    cloud.nx = std::move(vertex.scalars[3]);
    cloud.ny = std::move(vertex.scalars[4]);
    cloud.nz = std::move(vertex.scalars[5]);
  }
  detail::finalize_cloud(cloud, name, report);
  return cloud;
}

}  // namespace quadrics::io
