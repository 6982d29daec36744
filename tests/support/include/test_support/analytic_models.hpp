#pragma once
// Hand-built models of analytic quadric surfaces, independent of the reconstruction code: a
// surface (sphere, ellipsoid, hyperboloid...) cut into the cells of a median-split kD-tree,
// every cell holding the surface's exact quadric expressed in the cell's own local frame, as
// the reconstruction stores it (build_model, sphere_model, jittered_sphere_model,
// two_surface_model); the one-cell unit sphere (unit_sphere_model); and the pieces to build
// other cells by hand (ellipsoid, in_frame, crosses, plane_cell). Needs quadric_core only.
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <functional>
#include <utility>
#include <vector>

#include "quadric_core/model.hpp"

namespace quadrics::test {

// F(x) = x^T Q x + 2 q.x + k in the model's normalized frame.
struct AnalyticQuadric {
  std::array<std::array<double, 3>, 3> Q{};  // zero-initialized
  quadrics::Vec3 q{0, 0, 0};
  double k = 0;

  double eval(const quadrics::Vec3& x) const {
    double f = k;
    for (int i = 0; i < 3; ++i) {
      f += 2 * q[i] * x[i];
      for (int j = 0; j < 3; ++j) f += x[i] * Q[i][j] * x[j];
    }
    return f;
  }
};

// (x - c)^T diag(1/r^2) (x - c) - 1 (an ellipsoid; a sphere when the radii are equal).
inline AnalyticQuadric ellipsoid(quadrics::Vec3 c, quadrics::Vec3 r) {
  AnalyticQuadric f;
  f.k = -1;
  for (int i = 0; i < 3; ++i) {
    const double w = 1 / (r[i] * r[i]);
    f.Q[i][i] = w;
    f.q[i] = -w * c[i];
    f.k += w * c[i] * c[i];
  }
  return f;
}

// The same function in a LocalFrame (x = center + l / inv_scale), divided by h^2 (h =
// 1 / inv_scale) so the coefficients stay O(1) in small cells.
inline quadrics::core::Quadric in_frame(const AnalyticQuadric& f,
                                        const quadrics::core::LocalFrame& frame) {
  const double h = 1 / frame.inv_scale;
  const auto& c = frame.center;
  quadrics::Vec3 lin;  // Q c + q
  for (int i = 0; i < 3; ++i) {
    lin[i] = f.q[i];
    for (int j = 0; j < 3; ++j) lin[i] += f.Q[i][j] * c[j];
  }
  quadrics::core::Quadric out;
  out.c = {f.Q[0][0], f.Q[0][1],  f.Q[0][2], lin[0] / h, f.Q[1][1],
           f.Q[1][2], lin[1] / h, f.Q[2][2], lin[2] / h, f.eval(c) / (h * h)};
  return out;
}

// Whether the zero set crosses the box (sign change on a 9^3 grid: enough for smooth test
// surfaces in cells not much smaller than their curvature radius).
inline bool crosses(const AnalyticQuadric& f, const quadrics::Box3& b) {
  bool pos = false, neg = false;
  constexpr int n = 8;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j)
      for (int k = 0; k <= n; ++k) {
        const quadrics::Vec3 p{b.lo[0] + b.extent(0) * i / n, b.lo[1] + b.extent(1) * j / n,
                               b.lo[2] + b.extent(2) * k / n};
        (f.eval(p) >= 0 ? pos : neg) = true;
      }
  return pos && neg;
}

// A complete tree to `depth` levels over the unit cube, median splits on the longest axis.
// `surface_of(box)` picks the analytic surface of a cell (lets a model mix several surfaces).
// Inner nodes get error 1 (never meet a level), leaves error 0.
inline quadrics::core::Model build_model(
    int depth, const std::function<AnalyticQuadric(const quadrics::Box3&)>& surface_of,
    quadrics::core::ModelTransform transform = {}) {
  quadrics::core::Model model;
  model.transform = transform;
  model.diagonal = std::sqrt(3.0);
  model.nodes.push_back({});
  model.nodes[0].surface.box = quadrics::Box3({0, 0, 0}, {1, 1, 1});
  std::vector<std::pair<std::uint32_t, int>> todo{{0, 0}};
  // Breadth-first so children are allocated in pairs after their parents.
  for (std::size_t next = 0; next < todo.size(); ++next) {
    const auto [index, level] = todo[next];
    quadrics::core::TreeNode node = model.nodes[index];
    quadrics::core::ClippedQuadric& cell = node.surface;
    const AnalyticQuadric f = surface_of(cell.box);
    cell.frame.center = cell.box.center();
    cell.frame.inv_scale = 1 / cell.box.diagonal();
    cell.quadric = in_frame(f, cell.frame);
    // Inner nodes are never empty (their children decide); leaves hold surface if it crosses.
    cell.kind = level < depth || crosses(f, cell.box) ? quadrics::core::CellKind::General
                                                      : quadrics::core::CellKind::Empty;
    node.depth = std::uint8_t(level);
    node.point_count = cell.kind == quadrics::core::CellKind::Empty ? 0 : 100;
    node.error = level < depth ? 1.0 : 0.0;
    if (level < depth) {
      const int axis = cell.box.longest_axis();
      node.split_axis = std::uint8_t(axis);
      node.split = cell.box.center(axis);
      node.first_child = std::uint32_t(model.nodes.size());
      quadrics::core::TreeNode lo, hi;
      lo.surface.box = hi.surface.box = cell.box;
      lo.surface.box.hi[axis] = hi.surface.box.lo[axis] = node.split;
      model.nodes.push_back(lo);
      model.nodes.push_back(hi);
      todo.push_back({node.first_child, level + 1});
      todo.push_back({node.first_child + 1, level + 1});
    }
    model.nodes[index] = node;
  }
  return model;
}

// An axis-aligned cube of half-size `half` centred in the unit cube, as sharp-feature cells:
// every node (of build_model's tree to `depth`) holds the corner function of its octant,
// max of the three faces that octant sees (each a plane with unit gradient in local units),
// so F = max(|x - 1/2|, |y - 1/2|, |z - 1/2|) - half exactly. Leaves the surface does not cross
// are empty.
inline quadrics::core::Model cube_model(int depth, double half = 0.3,
                                        quadrics::core::ModelTransform transform = {}) {
  quadrics::core::Model model = build_model(
      depth,
      [](const quadrics::Box3&) {
        return ellipsoid({0.5, 0.5, 0.5}, {1, 1, 1});
      },
      transform);
  auto cube = [&](const quadrics::Vec3& p) {
    double f = -1e300;
    for (int a = 0; a < 3; ++a) f = std::max(f, std::abs(p[a] - 0.5) - half);
    return f;
  };
  for (quadrics::core::TreeNode& node : model.nodes) {
    quadrics::core::ClippedQuadric& c = node.surface;
    const double k = c.frame.inv_scale;
    for (int a = 0; a < 3; ++a) {
      const double side = c.box.center(a) >= 0.5 ? 1.0 : -1.0;
      quadrics::core::Quadric q;
      q.c[std::size_t(3 + (a == 1 ? 3 : a == 2 ? 5 : 0))] = 0.5 * side;
      q.c[9] = k * (side * (c.frame.center[a] - 0.5) - half);
      c.sheet(a) = q;
    }
    c.sheet_count = 3;
    c.outer = c.inner = quadrics::core::SheetOp::Max;
    bool pos = false, neg = false;
    constexpr int n = 8;
    for (int i = 0; i <= n; ++i)
      for (int j = 0; j <= n; ++j)
        for (int l = 0; l <= n; ++l)
          (cube({c.box.lo[0] + c.box.extent(0) * i / n, c.box.lo[1] + c.box.extent(1) * j / n,
                 c.box.lo[2] + c.box.extent(2) * l / n}) >= 0
               ? pos
               : neg) = true;
    const bool empty_leaf = node.is_leaf() && !(pos && neg);
    c.kind = empty_leaf ? quadrics::core::CellKind::Empty : quadrics::core::CellKind::Corner;
    if (empty_leaf) c.sheet_count = 1;
    node.point_count = empty_leaf ? 0 : 100;
  }
  return model;
}

// One cell, the root, over [-1.25, 1.25]^3 in the identity frame (center 0, scale 1), holding
// the unit sphere x^2 + y^2 + z^2 - 1: coefficients {1, 0, 0, 0, 1, 0, 0, 1, 0, -1} exactly.
inline quadrics::core::Model unit_sphere_model() {
  quadrics::core::Model model;
  quadrics::core::TreeNode root;
  root.surface.box =
      quadrics::Box3(quadrics::Vec3::Constant(-1.25), quadrics::Vec3::Constant(1.25));
  root.surface.quadric = in_frame(ellipsoid({0, 0, 0}, {1, 1, 1}), root.surface.frame);
  root.surface.kind = quadrics::core::CellKind::General;
  root.point_count = 100;
  model.nodes = {root};
  model.diagonal = root.box().diagonal();
  return model;
}

// A sphere of radius 0.35 in the unit cube, 2^depth cells.
inline quadrics::core::Model sphere_model(int depth = 9, quadrics::core::ModelTransform t = {}) {
  const AnalyticQuadric s = ellipsoid({0.5, 0.5, 0.5}, {0.35, 0.35, 0.35});
  return build_model(
      depth, [s](const quadrics::Box3&) { return s; }, t);
}

// sphere_model with every node's sphere of its own radius, 0.35 + jitter * u with u in
// [-1, 1] a hash of the node's box: neighbouring cells disagree by up to 2 jitter (as fits of
// one surface do), so their clipped quadrics leave cracks at the faces. Every cell's sphere is
// within `jitter` of the radius-0.35 one.
inline quadrics::core::Model jittered_sphere_model(int depth, double jitter,
                                                   quadrics::core::ModelTransform t = {}) {
  return build_model(
      depth,
      [jitter](const quadrics::Box3& box) {
        std::uint64_t h = 0x9E3779B97F4A7C15ull;
        for (int a = 0; a < 3; ++a) {  // splitmix64 over the box's corner coordinates
          h ^= std::bit_cast<std::uint64_t>(box.lo[a]) + 0x9E3779B97F4A7C15ull * (a + 1);
          h ^= std::bit_cast<std::uint64_t>(box.hi[a]) * 0xBF58476D1CE4E5B9ull;
          h = (h ^ (h >> 30)) * 0xBF58476D1CE4E5B9ull;
          h = (h ^ (h >> 27)) * 0x94D049BB133111EBull;
          h ^= h >> 31;
        }
        const double u = double(h >> 11) / double(1ull << 53) * 2 - 1;
        const double r = 0.35 + jitter * u;
        return ellipsoid({0.5, 0.5, 0.5}, {r, r, r});
      },
      t);
}

// Two different surfaces clipped to halves of the cube (x < 0.5: a sphere, else an
// ellipsoid), so cells hold different functions and the surface has a seam at x = 0.5.
inline quadrics::core::Model two_surface_model(int depth = 10,
                                               quadrics::core::ModelTransform t = {}) {
  const AnalyticQuadric a = ellipsoid({0.45, 0.5, 0.5}, {0.3, 0.3, 0.3});
  const AnalyticQuadric b = ellipsoid({0.55, 0.5, 0.5}, {0.4, 0.25, 0.3});
  return build_model(
      depth, [a, b](const quadrics::Box3& box) { return box.center(0) < 0.5 ? a : b; }, t);
}

// A cell holding the plane n.x = c (n a unit vector, normalized frame): G = n.x - c (up to
// rounding) and grad G = n.
inline quadrics::core::LeafCell plane_cell(
    const quadrics::Box3& box, const quadrics::Vec3& n, double c,
    quadrics::core::CellKind kind = quadrics::core::CellKind::General) {
  quadrics::core::LeafCell cell;
  cell.surface.box = box;
  cell.surface.kind = kind;
  cell.surface.frame.center = box.center();
  const double s = 1 / box.diagonal();
  cell.surface.frame.inv_scale = s;
  cell.surface.quadric.c = {0, 0,        0, n[0] / 2, 0,
                            0, n[1] / 2, 0, n[2] / 2, s * (n.dot(box.center()) - c)};
  return cell;
}

}  // namespace quadrics::test
