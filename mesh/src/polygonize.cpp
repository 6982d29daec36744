// Marching tetrahedra of clipped quadrics per leaf (mesh export); the blended surface's global
// grid is in blended_polygonize.cpp.
#include "mesh/polygonize.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <map>
#include <stdexcept>
#include <unordered_map>
#include <vector>

#include "blended_polygonize.hpp"
#include "quadric_core/intersect.hpp"
#include "util/error.hpp"

namespace quadrics::mesh {
namespace {

// Kuhn triangulation of the unit cube: for each permutation (a, b, c) of the axes the
// tetrahedron 0 -> e_a -> e_a + e_b -> (1,1,1). Corner index = x + 2y + 4z.
constexpr int kTets[6][4] = {{0, 1, 3, 7}, {0, 1, 5, 7}, {0, 2, 3, 7},
                             {0, 2, 6, 7}, {0, 4, 5, 7}, {0, 4, 6, 7}};

struct PositionHash {
  std::size_t operator()(const Vec3& p) const {
    std::uint64_t h = 0x9E3779B97F4A7C15ull;
    for (double v : p) h = (h ^ std::bit_cast<std::uint64_t>(v + 0.0)) * 0x100000001B3ull;
    return std::size_t(h ^ (h >> 29));
  }
};

class MeshBuilder {
 public:
  explicit MeshBuilder(io::TriangleMesh& mesh) : mesh_(mesh) {}

  std::uint32_t vertex(const Vec3& p, const Vec3& normal) {
    const Vec3 key{p[0] + 0.0, p[1] + 0.0, p[2] + 0.0};
    const auto [it, inserted] = index_.try_emplace(key, std::uint32_t(positions_.size()));
    if (inserted) {
      positions_.push_back(key);
      const double len =
          std::sqrt(normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2]);
      const double inv = len > 0 ? 1 / len : 0;
      normals_.push_back({normal[0] * inv, normal[1] * inv, normal[2] * inv});
    }
    return it->second;
  }

  // Adds the triangle a, b, c (or a, c, b when `flip`), skipping degenerate ones.
  void triangle(std::uint32_t a, std::uint32_t b, std::uint32_t c, bool flip) {
    if (a == b || b == c || a == c) return;
    if (flip) std::swap(b, c);
    mesh_.triangles.push_back({a, b, c});
  }

  void finish(const core::ModelTransform& transform) {
    mesh_.vertices.reserve(positions_.size());
    mesh_.normals.reserve(normals_.size());
    for (std::size_t i = 0; i < positions_.size(); ++i) {
      const Vec3 p = transform.to_input(positions_[i]);
      mesh_.vertices.push_back({float(p[0]), float(p[1]), float(p[2])});
      mesh_.normals.push_back(
          {float(normals_[i][0]), float(normals_[i][1]), float(normals_[i][2])});
    }
  }

 private:
  io::TriangleMesh& mesh_;
  std::unordered_map<Vec3, std::uint32_t, PositionHash> index_;
  std::vector<Vec3> positions_, normals_;
};

class CellPolygonizer {
 public:
  CellPolygonizer(const core::ClippedQuadric& cell, double step, const PolygonizeOptions& o,
                  MeshBuilder& out)
      : cell_(cell), out_(out) {
    for (int a = 0; a < 3; ++a) {
      const double cells = std::ceil(cell.box.extent(a) / step);
      n_[a] = int(std::clamp(cells, double(o.min_cells_per_leaf), double(o.max_cells_per_leaf)));
    }
  }

  void run() {
    sample();
    for (int k = 0; k < n_[2]; ++k)
      for (int j = 0; j < n_[1]; ++j)
        for (int i = 0; i < n_[0]; ++i) cube(i, j, k);
  }

 private:
  // Grid coordinate: the last vertex is exactly on the far face, so neighbours agree.
  double coord(int axis, int i) const {
    if (i == n_[axis]) return cell_.box.hi[axis];
    return cell_.box.lo[axis] + cell_.box.extent(axis) * (double(i) / n_[axis]);
  }
  std::size_t index(int i, int j, int k) const {
    return (std::size_t(k) * (n_[1] + 1) + j) * (n_[0] + 1) + i;
  }
  Vec3 position(std::size_t idx) const {
    const int i = int(idx % (n_[0] + 1));
    const int j = int((idx / (n_[0] + 1)) % (n_[1] + 1));
    const int k = int(idx / (std::size_t(n_[0] + 1) * (n_[1] + 1)));
    return {coord(0, i), coord(1, j), coord(2, k)};
  }
  // The local gradient: only its direction is used (the vertex normal).
  Vec3 gradient(const Vec3& p) const { return cell_.local_gradient(cell_.frame.to_local(p)); }

  void sample() {
    values_.resize(std::size_t(n_[0] + 1) * (n_[1] + 1) * (n_[2] + 1));
    for (std::size_t idx = 0; idx < values_.size(); ++idx) values_[idx] = cell_.eval(position(idx));
  }

  // The surface vertex on the grid edge (a, b), whose ends have opposite signs.
  std::uint32_t edge_vertex(std::size_t a, std::size_t b) {
    if (a > b) std::swap(a, b);  // one direction per edge: identical roots from both cells
    const std::uint64_t key = std::uint64_t(a) * values_.size() + b;
    if (const auto it = edges_.find(key); it != edges_.end()) return it->second;
    const Vec3 pa = position(a), pb = position(b);
    const Ray ray{pa, {pb[0] - pa[0], pb[1] - pa[1], pb[2] - pa[2]}};
    Vec3 p;
    if (const auto hit = core::intersect_ray(cell_, ray, 0, 1)) {
      for (int i = 0; i < 3; ++i) p[i] = pa[i] + hit->t * ray.direction[i];
    } else {  // rounding disagreed with the sampled signs: interpolate linearly
      const double fa = values_[a], fb = values_[b];
      const double t = fa / (fa - fb);
      for (int i = 0; i < 3; ++i) p[i] = pa[i] + t * ray.direction[i];
    }
    const std::uint32_t v = out_.vertex(p, gradient(p));
    edges_.emplace(key, v);
    return v;
  }

  void cube(int i, int j, int k) {
    std::size_t corner[8];
    for (int c = 0; c < 8; ++c) corner[c] = index(i + (c & 1), j + ((c >> 1) & 1), k + (c >> 2));
    for (const auto& tet : kTets) {
      std::size_t v[4];
      int inside = 0;
      for (int t = 0; t < 4; ++t) {
        v[t] = corner[tet[t]];
        inside += values_[v[t]] < 0;
      }
      if (inside == 0 || inside == 4) continue;
      tetrahedron(v);
    }
  }

  void tetrahedron(const std::size_t (&v)[4]) {
    std::size_t in[4], out[4];
    int ni = 0, no = 0;
    for (std::size_t x : v) (values_[x] < 0 ? in[ni++] : out[no++]) = x;
    // Winding is decided combinatorially from the orientation of the tetrahedron's grid
    // corners (never from the thin triangles themselves): seen from a corner a, the points on
    // its edges a-b, a-c, a-d turn like b, c, d, and for orient(a, b, c, d) > 0 the face
    // (b, c, d) faces away from a.
    if (ni == 1 || no == 1) {
      const std::size_t apex = ni == 1 ? in[0] : out[0];
      const std::size_t* o = ni == 1 ? out : in;
      const bool away_is_out = ni == 1;
      const bool positive = orientation(apex, o[0], o[1], o[2]) > 0;
      out_.triangle(edge_vertex(apex, o[0]), edge_vertex(apex, o[1]), edge_vertex(apex, o[2]),
                    positive != away_is_out);
      return;
    }
    // Two and two: the quad (p r, p s, q s, q r), outward when orient(p, q, r, s) > 0.
    const std::size_t p = in[0], q = in[1], r = out[0], s = out[1];
    const bool flip = orientation(p, q, r, s) < 0;
    const std::uint32_t pr = edge_vertex(p, r), ps = edge_vertex(p, s), qs = edge_vertex(q, s),
                        qr = edge_vertex(q, r);
    out_.triangle(pr, ps, qs, flip);
    out_.triangle(pr, qs, qr, flip);
  }

  // det(b - a, c - a, d - a) of grid corners: a grid-cell-sized, never-degenerate volume.
  double orientation(std::size_t a, std::size_t b, std::size_t c, std::size_t d) const {
    const Vec3 pa = position(a), pb = position(b), pc = position(c), pd = position(d);
    const Vec3 u{pb[0] - pa[0], pb[1] - pa[1], pb[2] - pa[2]};
    const Vec3 v{pc[0] - pa[0], pc[1] - pa[1], pc[2] - pa[2]};
    const Vec3 w{pd[0] - pa[0], pd[1] - pa[1], pd[2] - pa[2]};
    return u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) +
           u[2] * (v[0] * w[1] - v[1] * w[0]);
  }

  const core::ClippedQuadric& cell_;
  MeshBuilder& out_;
  int n_[3];
  std::vector<double> values_;
  std::unordered_map<std::uint64_t, std::uint32_t> edges_;
};

void check(const PolygonizeOptions& options) {
  if (options.resolution < 1 || options.min_cells_per_leaf < 1 ||
      options.max_cells_per_leaf < options.min_cells_per_leaf)
    quadrics::fail("polygonize", "resolution and cells per leaf must be >= 1");
}

io::TriangleMesh polygonize_mapped(std::span<const core::LeafCell> cells, const Box3& root,
                                   const PolygonizeOptions& options,
                                   const core::ModelTransform& transform) {
  check(options);
  const double longest = root.extent(root.longest_axis());
  const double step = longest > 0 ? longest / options.resolution : 1.0;
  io::TriangleMesh mesh;
  MeshBuilder builder(mesh);
  for (const core::LeafCell& cell : cells) {
    if (cell.surface.kind == core::CellKind::Empty) continue;
    CellPolygonizer(cell.surface, step, options, builder).run();
  }
  builder.finish(transform);
  return mesh;
}

}  // namespace

io::TriangleMesh polygonize(std::span<const core::LeafCell> cells, const Box3& root,
                            const PolygonizeOptions& options) {
  if (!options.blend) return polygonize_mapped(cells, root, options, core::ModelTransform());
  check(options);
  const core::CellSet set({cells.begin(), cells.end()}, core::ModelTransform(), true);
  return detail::polygonize_blended(set, root, options);
}

io::TriangleMesh polygonize(const core::CellSet& set, const Box3& root,
                            const PolygonizeOptions& options) {
  if (!set.blend()) return polygonize_mapped(set.cells(), root, options, set.transform());
  check(options);
  return detail::polygonize_blended(set, root, options);
}

io::TriangleMesh polygonize_model(const core::Model& model, std::optional<double> error_fraction,
                                  const PolygonizeOptions& options) {
  if (model.nodes.empty()) quadrics::fail("polygonize", "the model has no tree");
  if (!options.blend)
    return polygonize_mapped(model.cells(error_fraction), model.root_box(), options,
                             model.transform);
  check(options);
  const std::shared_ptr<const core::CellSet> set =
      core::CellSet::cut(model, error_fraction, true, options.blend_margin);
  return detail::polygonize_blended(*set, model.root_box(), options);
}

MeshTopology mesh_topology(const io::TriangleMesh& mesh) {
  MeshTopology t;
  t.vertices = mesh.vertices.size();
  t.triangles = mesh.triangles.size();
  struct EdgeUse {
    int count = 0, direction = 0;
  };
  std::unordered_map<std::uint64_t, EdgeUse> edges;
  edges.reserve(mesh.triangles.size() * 2);
  for (const auto& tri : mesh.triangles)
    for (int e = 0; e < 3; ++e) {
      const std::uint32_t a = tri[e], b = tri[(e + 1) % 3];
      EdgeUse& use = edges[(std::uint64_t(std::min(a, b)) << 32) | std::max(a, b)];
      ++use.count;
      use.direction += a < b ? 1 : -1;
    }
  for (const auto& [key, use] : edges) {
    if (use.count == 1)
      ++t.boundary_edges;
    else if (use.count > 2)
      ++t.non_manifold_edges;
    else if (use.direction != 0)
      ++t.inconsistent_edges;
  }
  return t;
}

}  // namespace quadrics::mesh
