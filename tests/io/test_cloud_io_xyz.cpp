// XYZ point clouds (io/src/cloud_io_xyz.cpp).
#include <cmath>

#include "io/cloud_io.hpp"
#include "test_support/io_util.hpp"

namespace quadrics {
namespace {

TEST(XyzCloud, ThreeAndSixColumnsWithComments) {
  const io::PointCloud three =
      io::parse_xyz_cloud("# a comment\n\n1 2 3\n  4\t5 6  # trailing\r\n+7,8,-9e-1\n", "t.xyz");
  ASSERT_EQ(three.size(), 3u);
  EXPECT_FALSE(three.has_normals());
  EXPECT_EQ(three.x[1], 4.0f);
  EXPECT_EQ(three.x[2], 7.0f);
  EXPECT_EQ(three.z[2], -0.9f);
  const io::PointCloud six = io::parse_xyz_cloud("0 0 0 0 0 2\n1 1 1 0 -3 0\n", "t.xyz");
  ASSERT_TRUE(six.has_normals());
  EXPECT_EQ(six.nz[0], 1.0f);
  EXPECT_EQ(six.ny[1], -1.0f);
}

TEST(XyzCloud, WriteReadRoundTripIsExact) {
  test::TempDir dir;
  io::PointCloud cloud;
  for (int i = 0; i < 500; ++i) {
    cloud.x.push_back(std::sin(0.37f * i) * 1e-7f);
    cloud.y.push_back(std::cos(0.11f * i) * 3e5f);
    cloud.z.push_back(1.0f / (i + 1));
    cloud.nx.push_back(0), cloud.ny.push_back(std::cos(0.2f * i)),
        cloud.nz.push_back(std::sin(0.2f * i));
  }
  io::write_cloud(dir.file("c.xyz"), cloud);
  const io::PointCloud back = io::read_cloud(dir.file("c.xyz"));
  EXPECT_EQ(back.x, cloud.x);
  EXPECT_EQ(back.y, cloud.y);
  EXPECT_EQ(back.z, cloud.z);
  ASSERT_EQ(back.ny.size(), cloud.ny.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) EXPECT_NEAR(back.ny[i], cloud.ny[i], 1e-6);
  cloud.nx.clear(), cloud.ny.clear(), cloud.nz.clear();
  io::write_xyz_cloud(dir.file("d.txt"), cloud);
  EXPECT_EQ(io::read_cloud(dir.file("d.txt")).x, cloud.x);
}

TEST(XyzCloudErrors, ColumnsNumbersAndValues) {
  EXPECT_ERROR_CONTAINS(io::parse_xyz_cloud("1 2 3 0 0 1\n# c\n4 5 6\n", "x.xyz"),
                        "x.xyz:3: expected 6 columns like line 1, found 3");
  EXPECT_ERROR_CONTAINS(io::parse_xyz_cloud("1 2 3\n4 5 6 7 8 9 10 11\n", "x.xyz"),
                        "x.xyz:2: expected 3 columns like line 1, found more than 7");
  EXPECT_ERROR_CONTAINS(io::parse_xyz_cloud("1 2 3 4\n", "x.xyz"),
                        "x.xyz:1: expected 3 (x y z) or 6");
  EXPECT_ERROR_CONTAINS(io::parse_xyz_cloud("1 2 3\n1 2 x3\n", "x.xyz"),
                        "x.xyz:2: bad number 'x3'");
  EXPECT_ERROR_CONTAINS(io::parse_xyz_cloud("1 2 3\n1 inf 3\n", "x.xyz"),
                        "x.xyz:2: coordinate inf is not finite");
  EXPECT_ERROR_CONTAINS(io::parse_xyz_cloud("1 2 3\nnan 2 3\n", "x.xyz"),
                        "x.xyz:2: coordinate nan is not finite");
  // Finite, but too large for a float: not called non-finite.
  EXPECT_ERROR_CONTAINS(io::parse_xyz_cloud("1 2 3\n1e39 2 3\n", "x.xyz"),
                        "x.xyz:2: coordinate 1e+39 is beyond float range (magnitude at most "
                        "3.40282e+38)");
  EXPECT_ERROR_CONTAINS(io::parse_xyz_cloud("1 2 3 nan 0 0\n", "x.xyz"),
                        "x.xyz:1: normal component nan is not finite");
  EXPECT_ERROR_CONTAINS(io::parse_xyz_cloud("# only comments\n\n", "x.xyz"), "x.xyz: empty cloud");
  EXPECT_ERROR_CONTAINS(io::parse_xyz_cloud("", "x.xyz"), "x.xyz: empty cloud");
  EXPECT_ERROR_CONTAINS(io::parse_xyz_cloud("1 1 1\n1 1 1\n", "x.xyz"),
                        "x.xyz: all 2 points are identical");
  io::CloudReadReport report;
  const io::PointCloud c =
      parse_xyz_cloud("0 0 0 0 0 0\n1 0 0 1 0 0\n0 1 0 0 1 0\n", "x.xyz", &report);
  EXPECT_EQ(report.dropped_zero_normals, 1u);
  EXPECT_EQ(c.size(), 2u);
}

}  // namespace
}  // namespace quadrics
