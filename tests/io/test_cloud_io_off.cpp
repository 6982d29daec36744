// OFF files read as point clouds (io/src/cloud_io_off.cpp).
#include <cmath>

#include "io/cloud_io.hpp"
#include "test_support/io_util.hpp"

namespace quadrics {
namespace {

// An octahedron: every vertex has four faces of equal area, so its area-weighted normal
// points along the vertex itself.
const char* kOctahedron =
    "OFF\n# octahedron\n6 8 0\n"
    "1 0 0\n-1 0 0\n0 1 0\n0 -1 0\n0 0 1\n0 0 -1\n"
    "3 0 2 4\n3 2 1 4\n3 1 3 4\n3 3 0 4\n3 2 0 5\n3 1 2 5\n3 3 1 5\n3 0 3 5\n";

TEST(OffCloud, FacesGiveAreaWeightedVertexNormals) {
  const io::PointCloud c = io::parse_off_cloud(kOctahedron, "o.off");
  ASSERT_EQ(c.size(), 6u);
  ASSERT_TRUE(c.has_normals());
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_NEAR(c.nx[i], c.x[i], 1e-6) << i;
    EXPECT_NEAR(c.ny[i], c.y[i], 1e-6) << i;
    EXPECT_NEAR(c.nz[i], c.z[i], 1e-6) << i;
  }
}

TEST(OffCloud, AreaWeightingFavoursTheLargerFace) {
  // Vertex 0 is shared by a big triangle in z=0 (normal +z) and a small one in x=0 (normal +x).
  const io::PointCloud c = io::parse_off_cloud(
      "OFF\n5 2 0\n0 0 0\n4 0 0\n0 4 0\n0 0 1\n0 -1 0\n3 0 1 2\n3 0 3 4\n", "w.off");
  // Areas 8 and 0.5: normal direction (0.5, 0, 8) normalized.
  const double len = std::sqrt(0.25 + 64.0);
  EXPECT_NEAR(c.nx[0], 0.5 / len, 1e-6);
  EXPECT_NEAR(c.nz[0], 8.0 / len, 1e-6);
}

TEST(OffCloud, VerticesOnlyAndNoff) {
  const io::PointCloud plain = io::parse_off_cloud("OFF 3 0 0\n0 0 0\n1 0 0\n0 1 0\n", "p.off");
  EXPECT_EQ(plain.size(), 3u);
  EXPECT_FALSE(plain.has_normals());
  const io::PointCloud noff =
      io::parse_off_cloud("NOFF\n2 0 0\n0 0 0 0 0 2\n1 0 0 0 1 0\n", "n.off");
  ASSERT_TRUE(noff.has_normals());
  EXPECT_EQ(noff.nz[0], 1.0f);
  test::TempDir dir;
  EXPECT_EQ(io::read_cloud(dir.write("o.off", kOctahedron)).size(), 6u);
  // Unreferenced vertices have no normal: dropped and counted.
  io::CloudReadReport report;
  const io::PointCloud partial =
      parse_off_cloud("OFF\n4 1 0\n0 0 0\n1 0 0\n0 1 0\n5 5 5\n3 0 1 2\n", "u.off", &report);
  EXPECT_EQ(partial.size(), 3u);
  EXPECT_EQ(report.dropped_zero_normals, 1u);
}

TEST(OffCloudErrors, BadInput) {
  EXPECT_ERROR_CONTAINS(io::parse_off_cloud("OFF\n3 0 0\n0 0 0\n1 0 0\n", "x.off"),
                        "x.off: truncated: vertex 2 of 3");
  EXPECT_ERROR_CONTAINS(io::parse_off_cloud("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n", "x.off"),
                        "x.off: truncated: face 0 of 1");
  EXPECT_ERROR_CONTAINS(io::parse_off_cloud("OFF\n2 0 0\n0 0 0\n1 0 0\n0 1 0\n", "x.off"),
                        "unexpected data after the last face");
  EXPECT_ERROR_CONTAINS(io::parse_off_cloud("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", "x.off"),
                        "face 0: vertex index 3 out of range (3 vertices)");
  EXPECT_ERROR_CONTAINS(io::parse_off_cloud("OFF\n3 0 0\n0 0 0\n1 nan 0\n0 1 0\n", "x.off"),
                        "x.off: line 4: vertex 1: coordinate nan is not finite");
  EXPECT_ERROR_CONTAINS(io::parse_off_cloud("OFF\n3 0 0\n0 0 0\n1 -1e39 0\n0 1 0\n", "x.off"),
                        "x.off: line 4: vertex 1: coordinate -1e+39 is beyond float range");
  EXPECT_ERROR_CONTAINS(io::parse_off_cloud("OFF\n0 0 0\n", "x.off"),
                        "x.off: mesh has no vertices");
  EXPECT_ERROR_CONTAINS(io::parse_off_cloud("PFF\n", "x.off"), "x.off: not an OFF file");
  EXPECT_ERROR_CONTAINS(io::parse_off_cloud("OFF\n3 0 0\n1 1 1\n1 1 1\n1 1 1\n", "x.off"),
                        "all 3 points are identical");
}

}  // namespace
}  // namespace quadrics
