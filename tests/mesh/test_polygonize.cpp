// Mesh export (mesh/src/polygonize.cpp, blended_polygonize.cpp): marching tetrahedra of the
// blended surface on one grid and of clipped quadrics per leaf, on analytic sphere cells
// (tests/support), and mesh topology.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <Eigen/Geometry>

#include <cmath>

#include "mesh/mesh_distance.hpp"
#include "mesh/polygonize.hpp"
#include "test_support/analytic_models.hpp"
#include "test_support/solids.hpp"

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
  SCOPED_TRACE("expect_sphere");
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
  for (const bool blend : {true, false}) {
    SCOPED_TRACE(blend ? "blended" : "clipped");
    mesh::PolygonizeOptions o;
    o.resolution = 40;
    o.blend = blend;
    const io::TriangleMesh m = polygonize(std::span(&cell, 1), cell.surface.box, o);
    expect_sphere(m, {0.5, 0.5, 0.5}, 0.3);
    const mesh::MeshTopology t = mesh::mesh_topology(m);
    EXPECT_TRUE(t.watertight()) << t.boundary_edges << " " << t.non_manifold_edges << " "
                                << t.inconsistent_edges;
    EXPECT_EQ(t.vertices - t.triangles / 2, 2u);  // Euler characteristic of a sphere: V - E + F
  }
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
  for (const bool blend : {true, false}) {
    SCOPED_TRACE(blend ? "blended" : "clipped");
    mesh::PolygonizeOptions o;
    o.resolution = 32;
    o.blend = blend;
    const io::TriangleMesh m = polygonize_model(model, 0.001, o);
    expect_sphere(m, {11, 1, -4}, 0.7);  // input coordinates: 0.5 * 2 + offset, radius 0.35 * 2
    const mesh::MeshTopology t = mesh::mesh_topology(m);
    EXPECT_TRUE(t.watertight()) << t.boundary_edges << " " << t.non_manifold_edges << " "
                                << t.inconsistent_edges;

    // One octant alone is an open patch (blended: the grid's vertices more than a step from
    // the cell are undefined, those within a step extend f beyond the box): the boundary is
    // reported.
    const auto cells = model.cells(0.001);
    ASSERT_EQ(cells.size(), 8u);
    const io::TriangleMesh part = polygonize(std::span(cells.data(), 1), model.root_box(), o);
    EXPECT_GT(mesh::mesh_topology(part).boundary_edges, 10u);
    EXPECT_GT(part.triangles.size(), 50u);
    const double beyond = (blend ? 1.0 / o.resolution : 0) + 1e-7;
    for (const auto& v : part.vertices)
      for (int k = 0; k < 3; ++k) {
        EXPECT_GE(v[k], cells[0].surface.box.lo[k] - beyond);
        EXPECT_LE(v[k], cells[0].surface.box.hi[k] + beyond);
      }
  }
}

// The sphere of sphere_model cut with coarser cells for x < 0.5 (depth 6: 1/4 cubes) than
// elsewhere (depth 9: 1/8 cubes, the ones missing the sphere empty): T-junctions on x = 0.5.
// Every cell holds the same sphere in its own frame (G_j = F_j / inv_scale_j differ by a
// positive factor), so the blended zero set is the exact sphere.
core::Model t_junction_sphere_model() {
  core::Model model = test::sphere_model(9);
  for (core::TreeNode& node : model.nodes)
    if (node.depth == 6 && node.box().center(0) < 0.5) node.error = 0;
  return model;
}

void expect_closed_sphere(const io::TriangleMesh& m) {
  expect_sphere(m, {0.5, 0.5, 0.5}, 0.35);
  const mesh::MeshTopology t = mesh::mesh_topology(m);
  EXPECT_EQ(t.boundary_edges, 0u);
  EXPECT_EQ(t.non_manifold_edges, 0u);
  EXPECT_EQ(t.inconsistent_edges, 0u);
  EXPECT_TRUE(t.watertight());
  EXPECT_EQ(t.vertices - t.triangles / 2, 2u);  // one closed sphere: V - E + F = 2
}

TEST(Polygonize, BlendedSphereOfManyCellsIsWatertight) {
  const core::Model model = test::sphere_model(9);
  const auto cells = model.cells(0.001);
  ASSERT_EQ(cells.size(), 128u);  // of 512 leaves, those the sphere crosses
  mesh::PolygonizeOptions o;
  o.resolution = 64;
  expect_closed_sphere(polygonize_model(model, 0.001, o));
  // The same through a CellSet (which decides blended or not by itself).
  const auto set = core::CellSet::cut(model, 0.001);
  const io::TriangleMesh m = mesh::polygonize(*set, model.root_box(), o);
  EXPECT_EQ(m.vertices, polygonize_model(model, 0.001, o).vertices);
  // Each clipped leaf has its own frame and grid: the pieces do not share their seams.
  o.blend = false;
  EXPECT_GT(mesh::mesh_topology(polygonize_model(model, 0.001, o)).boundary_edges, 100u);
  const auto clipped = core::CellSet::cut(model, 0.001, false);
  EXPECT_EQ(mesh::polygonize(*clipped, model.root_box(), o).vertices,
            polygonize_model(model, 0.001, o).vertices);
}

TEST(Polygonize, BlendedSphereWithTJunctionsIsWatertight) {
  const core::Model model = t_junction_sphere_model();
  const auto cells = model.cells(0.001);
  std::size_t big = 0, small = 0;
  for (const auto& c : cells) ++(c.surface.box.extent(0) > 0.2 ? big : small);
  ASSERT_EQ(big, 32u);  // the x < 0.5 half in 1/4 cubes, all of them non-empty
  ASSERT_EQ(small, 64u);
  for (const int resolution : {48, 61}) {  // 61: grid planes off the cells' faces
    SCOPED_TRACE(resolution);
    mesh::PolygonizeOptions o;
    o.resolution = resolution;
    expect_closed_sphere(polygonize_model(model, 0.001, o));
  }
}

TEST(Polygonize, BlendedSeamOfTwoSurfacesIsOnTheSurface) {
  // Different functions on either side of x = 0.5, meeting only through the blend; coarser
  // cells for x < 0.5 again.
  core::Model model = test::two_surface_model(10);
  for (core::TreeNode& node : model.nodes)
    if (node.depth == 7 && node.box().center(0) < 0.5) node.error = 0;
  mesh::PolygonizeOptions o;
  o.resolution = 80;
  const io::TriangleMesh m = polygonize_model(model, 0.001, o);
  ASSERT_GT(m.triangles.size(), 1000u);
  // The two functions disagree near the seam, where the blended surface runs into cells the
  // support marks empty (they miss the surface of their own side): open there, but manifold
  // and consistently oriented.
  const mesh::MeshTopology t = mesh::mesh_topology(m);
  EXPECT_EQ(t.non_manifold_edges, 0u);
  EXPECT_EQ(t.inconsistent_edges, 0u);
  EXPECT_LT(t.boundary_edges, m.triangles.size() / 100);
  EXPECT_GT(signed_volume(m), 0);  // outward
  // Vertices on the blended surface, normals its gradient, through a cell holding the vertex.
  // value() is f times the weights' sum (in [1/8, 8]): over |grad f| a distance to that
  // factor.
  const core::CellSet set(model.cells(0.001), model.transform);
  const double step = 1.0 / o.resolution;
  std::size_t checked = 0;
  for (std::size_t i = 0; i < m.vertices.size(); ++i) {
    const Vec3 p{m.vertices[i][0], m.vertices[i][1], m.vertices[i][2]};
    for (std::uint32_t k = 0; k < set.size(); ++k) {
      if (!set[k].surface.box.contains(p)) continue;
      const Vec3 g = set.gradient(k, p);
      const Vec3 n{m.normals[i][0], m.normals[i][1], m.normals[i][2]};
      EXPECT_GT(g.normalized().dot(n), 1 - 1e-5);
      EXPECT_LT(std::abs(set.value(k, p)) / g.norm(), 1e-4 * step) << i;
      ++checked;
      break;
    }
  }
  EXPECT_GT(checked, m.vertices.size() * 9 / 10);
}

TEST(Polygonize, BlendedOutputIsIndependentOfThreadCount) {
  const core::Model model = t_junction_sphere_model();
  mesh::PolygonizeOptions o;
  o.resolution = 150;  // several blocks of the grid on each axis
  auto run = [&](int threads) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    return polygonize_model(model, 0.001, o);
  };
  const io::TriangleMesh one = run(1), two = run(2), four = run(4);
  ASSERT_GT(one.triangles.size(), 10000u);
  EXPECT_EQ(one.vertices, two.vertices);
  EXPECT_EQ(one.normals, two.normals);
  EXPECT_EQ(one.triangles, two.triangles);
  EXPECT_EQ(one.vertices, four.vertices);
  EXPECT_EQ(one.triangles, four.triangles);
  expect_closed_sphere(one);
}

// How far the cube [0.5 - half, 0.5 + half]^3 of corner functions (test::cube_model),
// polygonized at `crease_angle`, is from the cube: the worst distance of points along its 12
// edges to the mesh, and of the mesh's vertices to the cube.
struct CubeMeshError {
  double crease = 0, vertices = 0;
  bool watertight = false;
  std::size_t triangles = 0;
};
CubeMeshError cube_mesh_error(double crease_angle, double half, int threads = 2) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
  mesh::PolygonizeOptions o;
  o.resolution = 35;  // the faces at 0.2, 0.8 (and the root's) half-way between grid planes
  o.crease_angle = crease_angle;
  const io::TriangleMesh m = polygonize_model(test::cube_model(3, half), std::nullopt, o);
  io::TriangleMesh cube = test::cube();
  for (auto& v : cube.vertices)
    for (float& x : v) x = float(0.5 + half * x);
  CubeMeshError e;
  e.watertight = mesh::mesh_topology(m).watertight();
  e.triangles = m.triangles.size();
  const mesh::MeshDistance to_mesh(m), to_cube(cube);
  for (int a = 0; a < 3; ++a)  // the edges along axis a
    for (const double u : {0.5 - half, 0.5 + half})
      for (const double v : {0.5 - half, 0.5 + half})
        for (int i = 0; i <= 200; ++i) {
          std::array<double, 3> p;
          p[std::size_t(a)] = 0.5 - half + 2 * half * i / 200;
          p[std::size_t((a + 1) % 3)] = u;
          p[std::size_t((a + 2) % 3)] = v;
          e.crease = std::max(e.crease, to_mesh.distance(p));
        }
  for (const auto& v : m.vertices)
    e.vertices = std::max(e.vertices, to_cube.distance({v[0], v[1], v[2]}));
  return e;
}

TEST(Polygonize, BlendedCreasesRunAlongTheCubesEdges) {
  constexpr double step = 1.0 / 35;
  // Inside the root box, and filling it (a solid's flat sides on its bounding box: the cap
  // is the root's face, its crease the box's edge).
  for (const double half : {0.3, 0.5}) {
    SCOPED_TRACE(half);
    const CubeMeshError sharp = cube_mesh_error(30, half), cut = cube_mesh_error(0, half);
    EXPECT_TRUE(sharp.watertight);
    EXPECT_TRUE(cut.watertight);
    // Marching alone cuts every crease by a good part of a step ...
    EXPECT_GT(cut.crease, 0.1 * step);
    // ... the crease vertices and flipped edges follow it, and stay on the faces.
    EXPECT_LT(sharp.crease, 1e-3 * step);
    EXPECT_LT(sharp.vertices, 1e-3 * step);
    EXPECT_LT(cut.vertices, 1e-3 * step);
    // The same mesh on any thread count.
    const CubeMeshError one = cube_mesh_error(30, half, 1);
    EXPECT_EQ(one.crease, sharp.crease);
    EXPECT_EQ(one.triangles, sharp.triangles);
  }
}

// One cell over the unit cube holding the edge function max(n1.(p - c), n2.(p - c)) of two
// planes through c = (0.5, 0.5, 0.5) whose crease runs obliquely through the grid: cubes that
// the crease only clips need their vertex moved along it. Points of the crease more than a
// few steps inside the root box, against the mesh: their mean distance in steps and the share
// within 1e-3 step.
struct CreaseError {
  double mean = 0, exact = 0;
};
CreaseError oblique_crease_error(double crease_angle) {
  const Vec3 n1 = Vec3(1, 0.5, 0.2).normalized(), n2 = Vec3(-0.3, 1, 0.4).normalized();
  core::Model model = test::build_model(0, [](const Box3&) {
    return test::ellipsoid({0.5, 0.5, 0.5}, {1, 1, 1});
  });
  core::ClippedQuadric& c = model.nodes[0].surface;
  for (int s = 0; s < 2; ++s) {
    const Vec3& n = s == 0 ? n1 : n2;
    core::Quadric q;  // 2 b.x with b = n / 2: the plane n.x = 0 with a unit gradient
    q.c[3] = 0.5 * n[0], q.c[6] = 0.5 * n[1], q.c[8] = 0.5 * n[2];
    q.c[9] = -n.dot(c.frame.to_local(Vec3(0.5, 0.5, 0.5)));
    c.sheet(s) = q;
  }
  c.sheet_count = 2;
  c.outer = core::SheetOp::Max;
  c.kind = core::CellKind::Edge;
  model.nodes[0].point_count = 100;
  mesh::PolygonizeOptions o;
  o.resolution = 40;
  o.crease_angle = crease_angle;
  const io::TriangleMesh m = polygonize_model(model, std::nullopt, o);
  EXPECT_TRUE(mesh::mesh_topology(m).watertight());
  const mesh::MeshDistance to_mesh(m);
  const Vec3 along = n1.cross(n2).normalized();
  CreaseError e;
  int points = 0;
  for (int i = -100; i <= 100; ++i, ++points) {
    const Vec3 p = Vec3(0.5, 0.5, 0.5) + along * (0.3 * i / 100);
    const double steps = to_mesh.distance({p[0], p[1], p[2]}) * o.resolution;
    e.mean += steps;
    e.exact += steps < 1e-3;
  }
  e.mean /= points, e.exact /= points;
  return e;
}

// Where the crease passes close to a grid edge (every few steps here) a gap of about a step
// stays cut (README, known limitations); elsewhere the mesh follows it to rounding.
TEST(Polygonize, BlendedObliqueCreaseIsMostlyAChainOfEdges) {
  const CreaseError cut = oblique_crease_error(0), sharp = oblique_crease_error(30);
  EXPECT_GT(cut.mean, 0.1);
  EXPECT_LT(cut.exact, 0.05);
  EXPECT_GT(sharp.exact, 0.6);
  EXPECT_LT(sharp.mean, 0.4 * cut.mean);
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
