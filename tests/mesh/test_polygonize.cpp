// Mesh export (mesh/src/polygonize.cpp): marching tetrahedra of clipped quadrics, on analytic
// sphere cells (tests/support), and mesh topology.
#include <gtest/gtest.h>

#include <cmath>

#include "mesh/polygonize.hpp"
#include "test_support/analytic_models.hpp"

namespace quadrics {
namespace {

constexpr double kPi = 3.14159265358979323846;

double signed_volume(const io::TriangleMesh& m) {
  double v = 0;
  for (const auto& t : m.triangles) {
    const auto &a = m.vertices[t[0]], &b = m.vertices[t[1]], &c = m.vertices[t[2]];
    v += (double(a[0]) * (double(b[1]) * c[2] - double(b[2]) * c[1]) -
          double(a[1]) * (double(b[0]) * c[2] - double(b[2]) * c[0]) +
          double(a[2]) * (double(b[0]) * c[1] - double(b[1]) * c[0])) /
         6;
  }
  return v;
}

void expect_sphere(const io::TriangleMesh& m, const Vec3& c, double r) {
  ASSERT_GT(m.triangles.size(), 100u);
  ASSERT_EQ(m.normals.size(), m.vertices.size());
  for (std::size_t i = 0; i < m.vertices.size(); ++i) {
    double d2 = 0, dot = 0;
    for (int k = 0; k < 3; ++k) {
      const double x = m.vertices[i][k] - c[k];
      d2 += x * x;
      dot += x * m.normals[i][k];
    }
    EXPECT_NEAR(std::sqrt(d2), r, 1e-6 * r);  // vertices are exact roots (float output)
    EXPECT_NEAR(dot / r, 1.0, 1e-5);          // unit outward normals
  }
  // Outward winding: positive volume, close to the sphere's (inscribed polyhedron).
  const double v = signed_volume(m), exact = 4.0 / 3 * kPi * r * r * r;
  EXPECT_GT(v, 0.97 * exact);
  EXPECT_LT(v, exact);
}

TEST(Polygonize, SphereInOneLeafIsWatertight) {
  core::LeafCell cell;
  cell.surface.box = Box3{{0, 0, 0}, {1, 1, 1}};
  cell.surface.frame.center = {0.45, 0.5, 0.55};
  cell.surface.frame.inv_scale = 1.6;
  cell.surface.kind = core::CellKind::General;
  cell.surface.quadric =
      test::in_frame(test::ellipsoid({0.5, 0.5, 0.5}, {0.3, 0.3, 0.3}), cell.surface.frame);
  mesh::PolygonizeOptions o;
  o.resolution = 40;
  const io::TriangleMesh m = polygonize(std::span(&cell, 1), cell.surface.box, o);
  expect_sphere(m, {0.5, 0.5, 0.5}, 0.3);
  const mesh::MeshTopology t = mesh::mesh_topology(m);
  EXPECT_TRUE(t.watertight()) << t.boundary_edges << " " << t.non_manifold_edges << " "
                              << t.inconsistent_edges;
  EXPECT_EQ(t.vertices - t.triangles / 2, 2u);  // Euler characteristic of a sphere: V - E + F
}

TEST(Polygonize, SphereAcrossEightLeavesIsWatertightAndClipped) {
  // The root split in 8 octants, one shared frame: neighbouring leaves compute identical roots
  // on shared faces, so the merged mesh is closed; each leaf only meshes inside its box.
  core::Model model;
  model.transform = core::ModelTransform(2.0, {10, 0, -5});
  core::TreeNode root;
  root.surface.box = Box3{{0, 0, 0}, {1, 1, 1}};
  root.surface.kind = core::CellKind::General;
  root.error = 1;  // coarse level: never chosen below
  root.surface.frame.center = {0.5, 0.5, 0.5};
  root.surface.frame.inv_scale = 1.3;
  root.surface.quadric =
      test::in_frame(test::ellipsoid({0.5, 0.5, 0.5}, {0.35, 0.35, 0.35}), root.surface.frame);
  model.nodes.push_back(root);
  // Depth-first octree as a binary kD-tree: x, then y, then z splits.
  std::vector<std::uint32_t> level{0};
  for (int axis = 0; axis < 3; ++axis) {
    std::vector<std::uint32_t> next;
    for (std::uint32_t p : level) {
      core::TreeNode& parent = model.nodes[p];
      parent.first_child = std::uint32_t(model.nodes.size());
      parent.split_axis = std::uint8_t(axis);
      parent.split = 0.5;
      core::TreeNode lo = parent, hi = parent;
      lo.first_child = hi.first_child = 0;
      lo.surface.box.hi[axis] = 0.5;
      hi.surface.box.lo[axis] = 0.5;
      lo.error = hi.error = axis == 2 ? 0.0 : 1.0;
      next.push_back(std::uint32_t(model.nodes.size()));
      model.nodes.push_back(lo);
      next.push_back(std::uint32_t(model.nodes.size()));
      model.nodes.push_back(hi);
    }
    level = next;
  }
  mesh::PolygonizeOptions o;
  o.resolution = 32;
  const io::TriangleMesh m = polygonize_model(model, 0.001, o);
  expect_sphere(m, {11, 1, -4}, 0.7);  // input coordinates: 0.5 * 2 + offset, radius 0.35 * 2
  const mesh::MeshTopology t = mesh::mesh_topology(m);
  EXPECT_TRUE(t.watertight()) << t.boundary_edges << " " << t.non_manifold_edges << " "
                              << t.inconsistent_edges;

  // One octant alone is an open patch: the boundary is reported.
  const auto cells = model.cells(0.001);
  ASSERT_EQ(cells.size(), 8u);
  const io::TriangleMesh part = polygonize(std::span(cells.data(), 1), model.root_box(), o);
  EXPECT_GT(mesh::mesh_topology(part).boundary_edges, 10u);
  for (const auto& v : part.vertices)
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(v[k], cells[0].surface.box.lo[k] - 1e-7);
      EXPECT_LE(v[k], cells[0].surface.box.hi[k] + 1e-7);
    }
}

TEST(Polygonize, TopologyCountsDefects) {
  io::TriangleMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}};  // a closed, outward tetrahedron
  EXPECT_TRUE(mesh::mesh_topology(m).watertight());
  m.triangles[3] = {0, 2, 3};  // flipped face
  EXPECT_EQ(mesh::mesh_topology(m).inconsistent_edges, 3u);
  m.triangles.pop_back();  // open
  EXPECT_EQ(mesh::mesh_topology(m).boundary_edges, 3u);
}

}  // namespace
}  // namespace quadrics
