// read_mesh / write_mesh: the CGAL bunny, OBJ via tinyobjloader, round trips, bad input.
#include <filesystem>

#include "io/triangle_mesh.hpp"
#include "test_support/io_util.hpp"

namespace quadrics {
namespace {

const std::filesystem::path kMeshes = std::filesystem::path(QUADRICS_DATA_DIR) / "meshes";

TEST(MeshIo, ReadsTheBunny) {
  const auto path = kMeshes / "bunny00.off";
  ASSERT_TRUE(std::filesystem::exists(path)) << path << " missing: run scenes/fetch-data.sh";
  const io::TriangleMesh mesh = io::read_mesh(path);
  EXPECT_EQ(mesh.vertices.size(), 37706u);  // the header says "37706 75408 0"
  EXPECT_EQ(mesh.triangles.size(), 75408u);
  EXPECT_TRUE(mesh.normals.empty());
}

io::TriangleMesh quad_and_triangle() {
  io::TriangleMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.5f, 0.5f, 1.25f}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}, {3, 2, 4}};
  return m;
}

TEST(MeshIo, ObjPolygonsAreTriangulated) {
  test::TempDir dir;
  const auto path = dir.write("m.obj",
                              "# quad and triangle\nmtllib missing.mtl\no thing\n"
                              "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 0.5 1.25\n"
                              "vn 0 0 1\nf 1//1 2//1 3//1 4//1\nf 4 3 5\n");
  const io::TriangleMesh m = io::read_mesh(path);
  ASSERT_EQ(m.vertices.size(), 5u);
  EXPECT_EQ(m.vertices[4][2], 1.25f);
  ASSERT_EQ(m.triangles.size(), 3u);
  EXPECT_EQ(m.triangles[2], (std::array<std::uint32_t, 3>{3, 2, 4}));
  EXPECT_TRUE(m.normals.empty());  // vertex 4 has no normal: none are kept
}

TEST(MeshIo, RoundTripsEveryFormat) {
  test::TempDir dir;
  for (bool with_normals : {false, true})
    for (const char* ext : {".off", ".ply", ".obj"}) {
      SCOPED_TRACE(std::string(ext) + (with_normals ? " with normals" : ""));
      io::TriangleMesh m = quad_and_triangle();
      m.vertices[1] = {0.1f, 1e-8f, -3.3333333f};
      if (with_normals) m.normals = {{0, 0, 1}, {0, 0, 1}, {0, 0.6f, 0.8f}, {0, 0, 1}, {1, 0, 0}};
      const auto path = dir.file(std::string("m") + ext);
      io::write_mesh(path, m);
      const io::TriangleMesh back = io::read_mesh(path);
      EXPECT_EQ(back.vertices, m.vertices);
      EXPECT_EQ(back.triangles, m.triangles);
      EXPECT_EQ(back.normals, m.normals);
    }
}

TEST(MeshIo, PlyMeshWithOtherEncodingsAndQuads) {
  const io::TriangleMesh m = io::parse_mesh(
      "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float "
      "z\n"
      "element face 1\nproperty list uchar uint vertex_index\nend_header\n"
      "0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n",
      io::MeshFormat::ply, "q.ply");
  ASSERT_EQ(m.triangles.size(), 2u);
  EXPECT_EQ(m.triangles[1], (std::array<std::uint32_t, 3>{0, 2, 3}));
}

TEST(MeshIoErrors, BadInput) {
  test::TempDir dir;
  EXPECT_ERROR_CONTAINS(io::read_mesh(dir.file("none.off")), "none.off: cannot open");
  EXPECT_ERROR_CONTAINS(io::read_mesh(dir.write("m.stl", "solid x\n")),
                        "m.stl: unknown mesh format");
  EXPECT_ERROR_CONTAINS(io::write_mesh(dir.file("m.stl"), quad_and_triangle()),
                        "m.stl: unknown mesh format");
  EXPECT_ERROR_CONTAINS(
      io::parse_mesh("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n", io::MeshFormat::off, "x.off"),
      "x.off: face 0 has 2 vertices");
  EXPECT_ERROR_CONTAINS(
      io::parse_mesh("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 -1\n", io::MeshFormat::off, "x.off"),
      "vertex index -1 out of range");
  EXPECT_ERROR_CONTAINS(
      io::parse_mesh("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n99999999999999999999 0 1\n",
                     io::MeshFormat::off, "x.off"),
      "bad vertex count");
  EXPECT_ERROR_CONTAINS(
      io::parse_mesh("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n5 0 1 2\n", io::MeshFormat::off, "x.off"),
      "face 0: expected 5 indices, found 3");
  EXPECT_ERROR_CONTAINS(io::parse_mesh("OFF\n2 0\n0 0\n1 0 0\n", io::MeshFormat::off, "x.off"),
                        "line 3: vertex 0 of 2: expected 3 values, found 2");
  EXPECT_ERROR_CONTAINS(io::parse_mesh("OFF BINARY\n", io::MeshFormat::off, "x.off"),
                        "binary OFF is not supported");
  EXPECT_ERROR_CONTAINS(io::parse_mesh("4OFF\n", io::MeshFormat::off, "x.off"),
                        "unsupported OFF variant '4OFF'");
  EXPECT_ERROR_CONTAINS(
      io::parse_mesh("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                     "property float z\nelement face 1\nproperty list uchar float vertex_indices\n"
                     "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
                     io::MeshFormat::ply, "f.ply"),
      "f.ply: list 'vertex_indices' has non-integer item type 'float'");
  EXPECT_ERROR_CONTAINS(
      io::parse_mesh("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                     "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                     "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n",
                     io::MeshFormat::ply, "f.ply"),
      "f.ply: face 0: vertex index 7 out of range (3 vertices)");
  EXPECT_ERROR_CONTAINS(
      io::parse_mesh("v 0 0 0\nv 1 0 0\nv 1e39 1 0\nf 1 2 3\n", io::MeshFormat::obj, "n.obj"),
      "n.obj: vertex 2 has a coordinate infinite, NaN or beyond float range");
  EXPECT_ERROR_CONTAINS(
      io::parse_mesh("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n", io::MeshFormat::obj, "i.obj"),
      "i.obj");
}

}  // namespace
}  // namespace quadrics
