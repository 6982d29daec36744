#pragma once
// Polyhedral solids with sharp edges and corners, as closed triangle meshes with outward
// winding (the sampler's face normals point out): the synthetic inputs of the sharp-feature
// tests and bench (issue 14). Each is about 2 units across, centred at the origin.
#include <array>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "io/triangle_mesh.hpp"

namespace quadrics::test {

// The polygon (counter-clockwise in xy) extruded from z = -1 to z = 1. Caps are fans from
// vertex 0, so the polygon must be star-shaped from it (convex, or an L from its reflex corner).
inline io::TriangleMesh prism(const std::vector<std::array<float, 2>>& polygon) {
  io::TriangleMesh m;
  const auto n = std::uint32_t(polygon.size());
  for (float z : {-1.f, 1.f})
    for (const auto& p : polygon) m.vertices.push_back({p[0], p[1], z});
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::uint32_t j = (i + 1) % n;
    m.triangles.push_back({i, j, n + j});  // side quad, outward for a CCW polygon
    m.triangles.push_back({i, n + j, n + i});
  }
  for (std::uint32_t i = 1; i + 1 < n; ++i) {
    m.triangles.push_back({0, i + 1, i});          // bottom, facing -z
    m.triangles.push_back({n, n + i, n + i + 1});  // top, facing +z
  }
  return m;
}

inline io::TriangleMesh cube() { return prism({{-1, -1}, {1, -1}, {1, 1}, {-1, 1}}); }

// A cylinder of radius 1 with flat caps: creases where the caps meet the side. 1024 facets keep
// the ground truth within 5e-6 of the round cylinder (1.4e-6 of its diagonal), below what the
// reconstruction's accuracy is measured at.
inline io::TriangleMesh capped_cylinder(int segments = 1024) {
  std::vector<std::array<float, 2>> circle;
  for (int i = 0; i < segments; ++i) {
    const double a = 2 * std::numbers::pi * i / segments;
    circle.push_back({float(std::cos(a)), float(std::sin(a))});
  }
  return prism(circle);
}

// The cube with one vertical edge cut off by a 45-degree chamfer (two 135-degree creases).
inline io::TriangleMesh chamfered_box() {
  return prism({{-1, -1}, {1, -1}, {1, 0.4f}, {0.4f, 1}, {-1, 1}});
}

// An L-shaped union of two boxes: a concave edge along z at the inner corner (vertex 0, from
// which the caps' fans see the whole L).
inline io::TriangleMesh l_shape() {
  return prism({{0, 0}, {-1, 0}, {-1, -1}, {1, -1}, {1, 1}, {0, 1}});
}

// A square pyramid: its apex is a corner of four faces.
inline io::TriangleMesh pyramid() {
  io::TriangleMesh m;
  m.vertices = {{-1, -1, -1}, {1, -1, -1}, {1, 1, -1}, {-1, 1, -1}, {0, 0, 1}};
  m.triangles = {{0, 2, 1}, {0, 3, 2}, {0, 1, 4}, {1, 2, 4}, {2, 3, 4}, {3, 0, 4}};
  return m;
}

struct NamedSolid {
  std::string name;
  io::TriangleMesh mesh;
};

inline std::vector<NamedSolid> sharp_solids() {
  return {{"cube", cube()},
          {"capped cylinder", capped_cylinder()},
          {"chamfered box", chamfered_box()},
          {"L-shape", l_shape()},
          {"pyramid", pyramid()}};
}

}  // namespace quadrics::test
