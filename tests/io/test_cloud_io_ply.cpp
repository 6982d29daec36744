// PLY point clouds: every encoding and scalar type, property naming, skipped extras, round
// trips and each kind of bad input.
#include <cmath>
#include <limits>
#include <vector>

#include "io/cloud_io.hpp"
#include "test_support/io_util.hpp"

namespace quadrics {
namespace {

using io::ply::Encoding;
using test::PlyBody;

constexpr io::ply::Encoding kEncodings[] = {Encoding::ascii, Encoding::binary_little_endian,
                                            Encoding::binary_big_endian};

// Four points with values every type can hold exactly.
const double kPoints[4][3] = {{1, 2, 3}, {4, 5, 6}, {7, 0, 9}, {10, 11, 12}};

std::string cloud_with_type(io::ply::Encoding encoding, const std::string& type) {
  std::string ply = "ply\n" + test::format_line(encoding) + "comment test\nelement vertex 4\n";
  for (const char* axis : {"x", "y", "z"}) ply += "property " + type + " " + axis + "\n";
  ply += "end_header\n";
  PlyBody body(encoding);
  for (const auto& p : kPoints) {
    for (double v : p) body.put(type, v);
    body.end_record();
  }
  return ply + body.bytes;
}

TEST(PlyCloud, EveryEncodingAndScalarType) {
  const char* types[] = {"char",  "uchar",  "short",   "ushort", "int",   "uint",
                         "float", "double", "int8",    "uint8",  "int16", "uint16",
                         "int32", "uint32", "float32", "float64"};
  for (io::ply::Encoding encoding : kEncodings)
    for (const char* type : types) {
      SCOPED_TRACE(std::string(test::encoding_name(encoding)) + " " + type);
      const io::PointCloud cloud = io::parse_ply_cloud(cloud_with_type(encoding, type), "t.ply");
      ASSERT_EQ(cloud.size(), 4u);
      EXPECT_FALSE(cloud.has_normals());
      for (std::size_t i = 0; i < 4; ++i) {
        EXPECT_EQ(cloud.x[i], kPoints[i][0]);
        EXPECT_EQ(cloud.y[i], kPoints[i][1]);
        EXPECT_EQ(cloud.z[i], kPoints[i][2]);
      }
    }
}

TEST(PlyCloud, NegativeAndFractionalValues) {
  for (io::ply::Encoding encoding : kEncodings) {
    const std::string header = "ply\n" + test::format_line(encoding) +
                               "element vertex 2\nproperty char x\nproperty double y\n"
                               "property float z\nend_header\n";
    PlyBody body(encoding);
    body.put("char", -7), body.put("double", 0.1), body.put("float", -2.5), body.end_record();
    body.put("char", 127), body.put("double", -1e-300), body.put("float", 3.25), body.end_record();
    const io::PointCloud c = io::parse_ply_cloud(header + body.bytes, "t.ply");
    ASSERT_EQ(c.size(), 2u);
    EXPECT_EQ(c.x[0], -7.0f);
    EXPECT_EQ(c.y[0], 0.1f);
    EXPECT_EQ(c.z[0], -2.5f);
    EXPECT_EQ(c.x[1], 127.0f);
    EXPECT_EQ(c.y[1], -0.0f);  // underflows to zero in float
    EXPECT_EQ(c.z[1], 3.25f);
  }
}

// Normals under both namings, extra properties (before, between and after) and extra elements
// (a face list before and after the vertices, a custom element) are all handled.
std::string rich_cloud(io::ply::Encoding encoding, bool normal_x_naming) {
  const std::string n0 = normal_x_naming ? "normal_x" : "nx";
  const std::string n1 = normal_x_naming ? "normal_y" : "ny";
  const std::string n2 = normal_x_naming ? "normal_z" : "nz";
  std::string ply = "ply\r\n" + test::format_line(encoding) +
                    "obj_info generated\n"
                    "element camera 1\nproperty float focal\nproperty list uchar float dist\n"
                    "element vertex 3\nproperty uchar red\nproperty double x\nproperty double y\n"
                    "property double z\nproperty float confidence\nproperty float " +
                    n0 + "\nproperty float " + n1 + "\nproperty float " + n2 +
                    "\nproperty list uint int extra\n"
                    "element face 2\nproperty list uchar int vertex_indices\nproperty uchar flags\n"
                    "end_header\n";
  PlyBody b(encoding);
  b.put("float", 35), b.put("uchar", 2), b.put("float", 1.5), b.put("float", 2.5), b.end_record();
  const double v[3][6] = {{0, 0, 0, 0, 0, 2}, {1, 0, 0, 0, 3, 0}, {0, 1, 0.5, -4, 0, 0}};
  for (const auto& p : v) {
    b.put("uchar", 255);
    for (int k = 0; k < 3; ++k) b.put("double", p[k]);
    b.put("float", 0.9);
    for (int k = 3; k < 6; ++k) b.put("float", p[k]);
    b.put("uint", 1), b.put("int", -5);
    b.end_record();
  }
  b.put("uchar", 3), b.put("int", 0), b.put("int", 1), b.put("int", 2), b.put("uchar", 7),
      b.end_record();
  b.put("uchar", 4), b.put("int", 0), b.put("int", 1), b.put("int", 2), b.put("int", 0),
      b.put("uchar", 7), b.end_record();
  return ply + b.bytes;
}

TEST(PlyCloud, NormalsExtraPropertiesAndElementsSkipped) {
  for (io::ply::Encoding encoding : kEncodings)
    for (bool normal_x : {false, true}) {
      SCOPED_TRACE(std::string(test::encoding_name(encoding)) + (normal_x ? " normal_x" : " nx"));
      const io::PointCloud c = io::parse_ply_cloud(rich_cloud(encoding, normal_x), "t.ply");
      ASSERT_EQ(c.size(), 3u);
      ASSERT_TRUE(c.has_normals());
      EXPECT_EQ(c.x[1], 1.0f);
      EXPECT_EQ(c.z[2], 0.5f);
      // Normals are normalized on read.
      EXPECT_EQ(c.nz[0], 1.0f);
      EXPECT_EQ(c.ny[1], 1.0f);
      EXPECT_EQ(c.nx[2], -1.0f);
      EXPECT_EQ(c.nx[0], 0.0f);
    }
}

TEST(PlyCloud, WriteReadRoundTripIsExact) {
  test::TempDir dir;
  io::PointCloud cloud;
  for (int i = 0; i < 1000; ++i) {
    cloud.x.push_back(std::sin(0.37f * i) * 12.5f);
    cloud.y.push_back(std::cos(0.11f * i) * 1e-3f);
    cloud.z.push_back(static_cast<float>(i) * 1e4f);
    const float a = 0.05f * i;
    cloud.nx.push_back(std::cos(a)), cloud.ny.push_back(std::sin(a)), cloud.nz.push_back(0);
  }
  const auto path = dir.file("c.ply");
  io::write_ply_cloud(path, cloud);
  const io::PointCloud back = io::read_cloud(path);
  ASSERT_EQ(back.size(), cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    EXPECT_EQ(back.x[i], cloud.x[i]);
    EXPECT_EQ(back.y[i], cloud.y[i]);
    EXPECT_EQ(back.z[i], cloud.z[i]);
    EXPECT_NEAR(back.nx[i], cloud.nx[i], 1e-6);
    EXPECT_NEAR(back.ny[i], cloud.ny[i], 1e-6);
  }
  // Without normals too, and via write_cloud's extension dispatch.
  cloud.nx.clear(), cloud.ny.clear(), cloud.nz.clear();
  io::write_cloud(dir.file("d.ply"), cloud);
  const io::PointCloud plain = io::read_cloud(dir.file("d.ply"));
  EXPECT_FALSE(plain.has_normals());
  EXPECT_EQ(plain.x, cloud.x);
}

TEST(PlyCloud, ContentSniffedForUnknownExtension) {
  test::TempDir dir;
  const auto path = dir.write("cloud.dat", cloud_with_type(io::ply::Encoding::ascii, "float"));
  EXPECT_EQ(io::read_cloud(path).size(), 4u);
}

// ---- bad input ------------------------------------------------------------------------------

std::string float_cloud_header(io::ply::Encoding encoding, const std::string& count) {
  return "ply\n" + test::format_line(encoding) + "element vertex " + count +
         "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
}

std::string float_body(io::ply::Encoding encoding, int points) {
  PlyBody b(encoding);
  for (int i = 0; i < points; ++i) {
    b.put("float", i), b.put("float", 2 * i), b.put("float", 1), b.end_record();
  }
  return b.bytes;
}

TEST(PlyCloudErrors, MissingFile) {
  EXPECT_ERROR_CONTAINS(io::read_cloud("/nonexistent/dir/x.ply"),
                        "/nonexistent/dir/x.ply: cannot open");
  test::TempDir dir;
  std::filesystem::create_directories(dir.file("d.ply"));
  EXPECT_ERROR_CONTAINS(io::read_cloud(dir.file("d.ply")), "is a directory");
}

TEST(PlyCloudErrors, TruncatedBody) {
  std::string le = float_cloud_header(io::ply::Encoding::binary_little_endian, "5") +
                   float_body(io::ply::Encoding::binary_little_endian, 5);
  le.resize(le.size() - 14);  // vertex 3 is cut short, vertex 4 missing
  EXPECT_ERROR_CONTAINS(io::parse_ply_cloud(le, "x.ply"),
                        "x.ply: truncated binary body: vertex 3 of 5");
  const std::string ascii =
      float_cloud_header(io::ply::Encoding::ascii, "5") + float_body(io::ply::Encoding::ascii, 3);
  EXPECT_ERROR_CONTAINS(io::parse_ply_cloud(ascii, "x.ply"),
                        "x.ply: truncated ascii body: vertex 3 of 5");
  // The faces after the vertices are cut too.
  std::string faces = rich_cloud(io::ply::Encoding::binary_big_endian, false);
  faces.resize(faces.size() - 3);
  EXPECT_ERROR_CONTAINS(io::parse_ply_cloud(faces, "x.ply"), "truncated binary body: face 1 of 2");
  // Header without end.
  EXPECT_ERROR_CONTAINS(io::parse_ply_cloud("ply\nformat ascii 1.0\nelement vertex 3\n", "x.ply"),
                        "not terminated by 'end_header'");
}

TEST(PlyCloudErrors, WrongVertexCount) {
  // Fewer declared than present: trailing data.
  const std::string le = float_cloud_header(io::ply::Encoding::binary_little_endian, "3") +
                         float_body(io::ply::Encoding::binary_little_endian, 4);
  EXPECT_ERROR_CONTAINS(io::parse_ply_cloud(le, "x.ply"), "trailing data after the last element");
  const std::string ascii =
      float_cloud_header(io::ply::Encoding::ascii, "3") + float_body(io::ply::Encoding::ascii, 4);
  EXPECT_ERROR_CONTAINS(io::parse_ply_cloud(ascii, "x.ply"),
                        "unexpected data after the last element on line 11");
  // More declared than present, a face line read as a vertex: too many values.
  const std::string with_faces =
      "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\n"
      "property float y\nproperty float z\nelement face 1\n"
      "property list uchar int vertex_indices\nend_header\n"
      "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  EXPECT_ERROR_CONTAINS(io::parse_ply_cloud(with_faces, "x.ply"),
                        "vertex 3 of 4: too many values on line 13");
  // Short ascii record.
  EXPECT_ERROR_CONTAINS(
      io::parse_ply_cloud(float_cloud_header(io::ply::Encoding::ascii, "2") + "1 2 3\n4 5\n",
                          "x.ply"),
      "vertex 1 of 2: too few values on line 9");
}

TEST(PlyCloudErrors, HugeCountsDoNotAllocate) {
  for (io::ply::Encoding encoding : kEncodings) {
    const std::string ply =
        float_cloud_header(encoding, "18446744073709551615") + float_body(encoding, 2);
    EXPECT_ERROR_CONTAINS(io::parse_ply_cloud(ply, "x.ply"), "truncated");
  }
  EXPECT_ERROR_CONTAINS(
      io::parse_ply_cloud(float_cloud_header(io::ply::Encoding::ascii, "18446744073709551616"),
                          "x.ply"),
      "bad count '18446744073709551616' for element 'vertex'");
  // A face list declaring 4 billion indices.
  std::string faces =
      "ply\nformat binary_little_endian 1.0\nelement vertex 0\nelement face 1\n"
      "property list uint int vertex_indices\nend_header\n";
  faces += std::string("\xff\xff\xff\xff", 4) + std::string(8, '\0');
  EXPECT_ERROR_CONTAINS(io::parse_ply_cloud(faces, "x.ply"), "truncated binary body: face 0 of 1");
}

TEST(PlyCloudErrors, UnknownFormatAndMalformedHeader) {
  test::TempDir dir;
  EXPECT_ERROR_CONTAINS(io::read_cloud(dir.write("x.abc", "hello world\n")),
                        "x.abc: unknown point-cloud format");
  EXPECT_ERROR_CONTAINS(io::parse_ply_cloud("plx\n", "x.ply"),
                        "x.ply: PLY header line 1: not a PLY file");
  EXPECT_ERROR_CONTAINS(io::read_cloud(dir.write("y.ply", "solid stl\n")),
                        "y.ply: PLY header line 1: not a PLY file");
  EXPECT_ERROR_CONTAINS(
      io::parse_ply_cloud("ply\nformat binary_middle_endian 1.0\nend_header\n", "x.ply"),
      "unknown format 'binary_middle_endian'");
  EXPECT_ERROR_CONTAINS(io::parse_ply_cloud("ply\nformat ascii 2.0\nend_header\n", "x.ply"),
                        "unsupported PLY version '2.0'");
  EXPECT_ERROR_CONTAINS(io::parse_ply_cloud("ply\nelement vertex 1\nend_header\n", "x.ply"),
                        "no format line");
  EXPECT_ERROR_CONTAINS(
      io::parse_ply_cloud("ply\nformat ascii 1.0\nproperty float x\nend_header\n", "x.ply"),
      "property before any element");
  EXPECT_ERROR_CONTAINS(io::parse_ply_cloud("ply\nformat ascii 1.0\nbogus\nend_header\n", "x.ply"),
                        "PLY header line 3: unknown header keyword 'bogus'");
  EXPECT_ERROR_CONTAINS(
      io::parse_ply_cloud("ply\nformat ascii 1.0\nelement face 0\nend_header\n", "x.ply"),
      "x.ply: no 'vertex' element");
  EXPECT_ERROR_CONTAINS(
      io::parse_ply_cloud(
          "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
          "end_header\n1 2\n",
          "x.ply"),
      "no 'z' property in element 'vertex'");
  EXPECT_ERROR_CONTAINS(
      io::parse_ply_cloud(
          "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
          "property float z\nproperty float nx\nproperty float ny\nend_header\n"
          "1 2 3 1 0\n2 2 2 1 0\n",
          "x.ply"),
      "only 2 of the 3 normal components");
  EXPECT_ERROR_CONTAINS(
      io::parse_ply_cloud(float_cloud_header(io::ply::Encoding::ascii, "2") + "1 2 3\n4 five 6\n",
                          "x.ply"),
      "vertex 1 of 2: bad value 'five' on line 9");
}

TEST(PlyCloudErrors, UnsupportedPropertyType) {
  EXPECT_ERROR_CONTAINS(
      io::parse_ply_cloud("ply\nformat binary_little_endian 1.0\nelement vertex 1\n"
                          "property int64 x\nend_header\n",
                          "x.ply"),
      "x.ply: PLY header line 4: unsupported property type 'int64' for 'x'");
  // Even on a property nobody asked for: its size is unknown, so it cannot be skipped.
  EXPECT_ERROR_CONTAINS(
      io::parse_ply_cloud("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                          "property half w\nend_header\n",
                          "x.ply"),
      "unsupported property type 'half' for 'w'");
  EXPECT_ERROR_CONTAINS(io::parse_ply_cloud("ply\nformat ascii 1.0\nelement face 1\n"
                                            "property list float int vertex_indices\nend_header\n",
                                            "x.ply"),
                        "list count type 'float' of 'vertex_indices' is not an integer type");
}

// A property or element named twice was accepted silently: readers took the first and ignored
// the second.
TEST(PlyCloudErrors, DuplicatePropertyOrElementIsRefusedByName) {
  EXPECT_ERROR_CONTAINS(
      io::parse_ply_cloud("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                          "property float y\nproperty float z\nproperty float x\nend_header\n"
                          "1 2 3 4\n",
                          "two.ply"),
      "two.ply: PLY header line 7: duplicate property 'x' in element 'vertex'");
  EXPECT_ERROR_CONTAINS(
      io::parse_ply_cloud("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                          "property float y\nproperty float z\nelement vertex 1\n"
                          "property float x\nend_header\n1 2 3\n4\n",
                          "two.ply"),
      "two.ply: PLY header line 7: duplicate element 'vertex'");
}

TEST(PlyCloudErrors, NonFiniteCoordinates) {
  EXPECT_ERROR_CONTAINS(
      io::parse_ply_cloud(
          float_cloud_header(io::ply::Encoding::ascii, "3") + "1 2 3\n4 nan 6\n7 8 9\n", "x.ply"),
      "x.ply: point 1 has a coordinate infinite, NaN or beyond float range");
  for (io::ply::Encoding encoding :
       {io::ply::Encoding::binary_little_endian, io::ply::Encoding::binary_big_endian}) {
    PlyBody b(encoding);
    b.put("float", 1), b.put("float", 2), b.put("float", 3);
    b.put("float", std::numeric_limits<float>::infinity()), b.put("float", 2), b.put("float", 3);
    EXPECT_ERROR_CONTAINS(io::parse_ply_cloud(float_cloud_header(encoding, "2") + b.bytes, "x.ply"),
                          "point 1 has a coordinate infinite, NaN or beyond float range");
  }
  // A double beyond float's range is infinite once stored.
  EXPECT_ERROR_CONTAINS(
      io::parse_ply_cloud(
          "ply\nformat ascii 1.0\nelement vertex 2\nproperty double x\nproperty double y\n"
          "property double z\nend_header\n1 2 3\n1e300 0 0\n",
          "x.ply"),
      "point 1 has a coordinate infinite, NaN or beyond float range");
  EXPECT_ERROR_CONTAINS(
      io::parse_ply_cloud(
          "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
          "property float z\nproperty float nx\nproperty float ny\nproperty float nz\n"
          "end_header\n1 2 3 0 0 1\n2 2 2 inf 0 0\n",
          "x.ply"),
      "point 1 has a normal infinite, NaN or beyond float range");
}

std::string normals_cloud(const std::vector<std::array<float, 6>>& points) {
  std::string ply = "ply\nformat binary_little_endian 1.0\nelement vertex " +
                    std::to_string(points.size()) + "\n";
  for (const char* n : {"x", "y", "z", "nx", "ny", "nz"})
    ply += std::string("property float ") + n + "\n";
  ply += "end_header\n";
  PlyBody b(io::ply::Encoding::binary_little_endian);
  for (const auto& p : points)
    for (float v : p) b.put("float", v);
  return ply + b.bytes;
}

TEST(PlyCloudErrors, ZeroLengthNormalsAreDroppedAndCounted) {
  io::CloudReadReport report;
  const io::PointCloud c = parse_ply_cloud(
      normals_cloud(
          {{0, 0, 0, 0, 0, 5}, {1, 0, 0, 0, 0, 0}, {0, 1, 0, 3, 4, 0}, {2, 2, 0, 0, 0, 1e-20f}}),
      "x.ply", &report);
  EXPECT_EQ(report.dropped_zero_normals, 2u);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c.y[1], 1.0f);
  EXPECT_FLOAT_EQ(c.nx[1], 0.6f);
  EXPECT_FLOAT_EQ(c.ny[1], 0.8f);
  EXPECT_ERROR_CONTAINS(
      io::parse_ply_cloud(normals_cloud({{0, 0, 0, 0, 0, 0}, {1, 0, 0, 0, 0, 0}}), "x.ply"),
      "x.ply: all 2 normals are zero-length");
}

TEST(PlyCloudErrors, EmptyAndDegenerateClouds) {
  EXPECT_ERROR_CONTAINS(
      io::parse_ply_cloud(float_cloud_header(io::ply::Encoding::binary_little_endian, "0"),
                          "x.ply"),
      "x.ply: empty cloud");
  EXPECT_ERROR_CONTAINS(
      io::parse_ply_cloud(
          float_cloud_header(io::ply::Encoding::ascii, "3") + "1 2 3\n1 2 3\n1 2 3\n", "x.ply"),
      "x.ply: all 3 points are identical");
  EXPECT_ERROR_CONTAINS(
      io::parse_ply_cloud(float_cloud_header(io::ply::Encoding::ascii, "1") + "1 2 3\n", "x.ply"),
      "all 1 points are identical");
}

}  // namespace
}  // namespace quadrics
