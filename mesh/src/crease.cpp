#include "crease.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

namespace quadrics::mesh::detail {
namespace {

// An eigenvalue of the tangent planes' normal matrix below this fraction of the largest is a
// direction the planes do not fix (along the crease; all three at a smooth patch). Two planes
// at 30 degrees with one vertex against five give about 0.036.
constexpr double kRankFraction = 0.01;

// The patch's distinct vertices, in first-use order.
std::vector<std::uint32_t> patch_vertices(std::span<const Triangle> patch) {
  std::vector<std::uint32_t> v;
  for (const Triangle& t : patch)
    for (const std::uint32_t i : t)
      if (std::find(v.begin(), v.end(), i) == v.end()) v.push_back(i);
  return v;
}

bool normals_spread(std::span<const std::uint32_t> vertices, std::span<const Vec3> normals,
                    double cos_angle) {
  for (std::size_t a = 0; a < vertices.size(); ++a)
    for (std::size_t b = a + 1; b < vertices.size(); ++b)
      if (normals[vertices[a]].dot(normals[vertices[b]]) < cos_angle) return true;
  return false;
}

// The directed edges used by exactly one triangle whose reverse no triangle uses, as one loop;
// nothing when an edge is used twice the same way, or the boundary is not a single loop.
std::optional<std::vector<std::array<std::uint32_t, 2>>> boundary_loop(
    std::span<const Triangle> patch) {
  std::vector<std::array<std::uint32_t, 2>> edges;
  for (const Triangle& t : patch)
    for (int e = 0; e < 3; ++e) edges.push_back({t[std::size_t(e)], t[std::size_t((e + 1) % 3)]});
  std::vector<std::array<std::uint32_t, 2>> open;
  for (const auto& e : edges) {
    const auto same = std::count(edges.begin(), edges.end(), e);
    const auto reverse = std::count(edges.begin(), edges.end(), std::array{e[1], e[0]});
    if (same != 1 || reverse > 1) return std::nullopt;
    if (reverse == 0) open.push_back(e);
  }
  if (open.size() < 3) return std::nullopt;
  std::vector<std::array<std::uint32_t, 2>> loop{open[0]};
  while (loop.size() < open.size()) {
    const auto next = std::find_if(open.begin(), open.end(),
                                   [&](const auto& e) { return e[0] == loop.back()[1]; });
    if (next == open.end() || (*next)[0] == loop[0][0]) return std::nullopt;
    loop.push_back(*next);
  }
  if (loop.back()[1] != loop[0][0]) return std::nullopt;
  return loop;
}

// The tangent planes (p_i, n_i) of a set of vertices, decomposed once: where they meet in the
// least-squares sense keeping the `rank` directions of largest eigenvalue (the others stay at
// the points' mean), and the direction of the smallest (along a crease, for rank 2).
class TangentPlanes {
 public:
  TangentPlanes(std::span<const std::uint32_t> vertices, std::span<const Vec3> positions,
                std::span<const Vec3> normals) {
    for (const std::uint32_t v : vertices) mean_ += positions[v];
    mean_ /= double(vertices.size());
    Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
    for (const std::uint32_t v : vertices) {
      const Vec3& n = normals[v];
      a += n * n.transpose();
      b_ += n * n.dot(positions[v] - mean_);
    }
    eigen_.compute(a);
  }

  std::optional<Vec3> meet(int rank) const {
    const Vec3 values = eigen_.eigenvalues();  // ascending
    if (values[3 - rank] < kRankFraction * values[2]) return std::nullopt;
    Vec3 x = mean_;
    for (int i = 3 - rank; i < 3; ++i) {
      const Vec3 axis = eigen_.eigenvectors().col(i);
      x += axis * (axis.dot(b_) / values[i]);
    }
    return x;
  }
  Vec3 free_axis() const { return eigen_.eigenvectors().col(0); }

 private:
  Vec3 mean_ = Vec3::Zero(), b_ = Vec3::Zero();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen_;
};

// The point of the line x + s d inside the box nearest to x (s clamped to the line's part in
// the box), or nothing when the line misses the box.
std::optional<Vec3> line_in_box(const Vec3& x, const Vec3& d, const Box3& box) {
  double lo = -std::numeric_limits<double>::infinity(), hi = -lo;
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0) {
      if (!(x[a] >= box.lo[a] && x[a] <= box.hi[a])) return std::nullopt;
      continue;
    }
    const double s0 = (box.lo[a] - x[a]) / d[a], s1 = (box.hi[a] - x[a]) / d[a];
    lo = std::max(lo, std::min(s0, s1));
    hi = std::min(hi, std::max(s0, s1));
  }
  if (!(lo <= hi)) return std::nullopt;
  const Vec3 p = x + std::clamp(0.0, lo, hi) * d;
  return Vec3{std::clamp(p[0], box.lo[0], box.hi[0]), std::clamp(p[1], box.lo[1], box.hi[1]),
              std::clamp(p[2], box.lo[2], box.hi[2])};
}

Vec3 triangle_normal(const Vec3& a, const Vec3& b, const Vec3& c) { return (b - a).cross(c - a); }

}  // namespace

bool patch_normals_spread(std::span<const Triangle> patch, std::span<const Vec3> normals,
                          double cos_angle) {
  return normals_spread(patch_vertices(patch), normals, cos_angle);
}

std::optional<CreaseFan> crease_fan(std::span<const Triangle> patch,
                                    std::span<const std::uint32_t> more,
                                    std::span<const Vec3> positions, std::span<const Vec3> normals,
                                    const Box3& cube, double cos_angle) {
  std::vector<std::uint32_t> vertices = patch_vertices(patch);
  const std::size_t own = vertices.size();
  for (const std::uint32_t v : more)
    if (std::find(vertices.begin(), vertices.end(), v) == vertices.end()) vertices.push_back(v);
  for (const std::uint32_t v : vertices)
    if (!(normals[v].squaredNorm() > 0.5)) return std::nullopt;  // no normal: no plane
  if (!normals_spread(vertices, normals, cos_angle)) return std::nullopt;
  auto loop = boundary_loop(patch);
  // A disk: V - E + F = 1, with E = (3F + boundary) / 2.
  if (!loop || 2 * (own + patch.size()) != 2 + 3 * patch.size() + loop->size()) return std::nullopt;
  // A corner's point if the planes fix one inside the cube, else an edge's.
  const double slack = 1e-9 * cube.largest_extent();
  auto in_cube = [&](const Vec3& p) {
    for (int a = 0; a < 3; ++a)
      if (!(p[a] >= cube.lo[a] - slack && p[a] <= cube.hi[a] + slack)) return false;
    return true;
  };
  const TangentPlanes planes(vertices, positions, normals);
  Vec3 x = Vec3::Zero();
  bool found = false;
  if (const auto corner = planes.meet(3); corner && in_cube(*corner)) x = *corner, found = true;
  // An edge's point: on the crease line, moved along it into the cube when the crease only
  // clips the cube (the line's point nearest the vertices lies beyond it).
  if (!found)
    if (const auto line = planes.meet(2))
      if (const auto on = line_in_box(*line, planes.free_axis(), cube)) x = *on, found = true;
  if (!found) return std::nullopt;
  for (const auto& [u, v] : *loop) {
    const Vec3 n = triangle_normal(x, positions[u], positions[v]);
    if (!(n.dot(normals[u] + normals[v]) > 0)) return std::nullopt;
  }
  Vec3 normal = Vec3::Zero();
  for (const std::uint32_t v : vertices) normal += normals[v];
  const double length = normal.norm();
  normal = length > 0 ? Vec3(normal / length) : normals[vertices[0]];
  return CreaseFan{x, normal, std::move(*loop)};
}

namespace {

Vec3 vec(const std::array<float, 3>& p) { return {p[0], p[1], p[2]}; }

std::uint64_t edge_key(std::uint32_t a, std::uint32_t b) {
  return (std::uint64_t(std::min(a, b)) << 32) | std::max(a, b);
}

class CreaseFlipper {
 public:
  CreaseFlipper(io::TriangleMesh& mesh, std::span<const std::uint8_t> feature)
      : mesh_(mesh), feature_(feature) {
    for (std::uint32_t t = 0; t < mesh.triangles.size(); ++t) {
      const Triangle& tri = mesh.triangles[t];
      if (!(feature[tri[0]] || feature[tri[1]] || feature[tri[2]])) continue;
      for (int e = 0; e < 3; ++e)
        add(edge_key(tri[std::size_t(e)], tri[std::size_t((e + 1) % 3)]), t);
    }
  }

  // One pass over the edges opposite a feature vertex, in key order.
  std::size_t pass() {
    std::vector<std::uint64_t> candidates;
    for (const auto& [key, faces] : edges_) {
      if (faces.count != 2) continue;
      const std::uint32_t u = std::uint32_t(key >> 32), v = std::uint32_t(key);
      if (feature_[opposite(faces.t[0], u, v)] && feature_[opposite(faces.t[1], u, v)])
        candidates.push_back(key);
    }
    std::sort(candidates.begin(), candidates.end());
    std::size_t flips = 0;
    for (const std::uint64_t key : candidates) flips += try_flip(key);
    return flips;
  }

 private:
  struct Faces {
    std::uint32_t t[2] = {0, 0};
    int count = 0;  // 3 stands for three or more
  };

  void add(std::uint64_t key, std::uint32_t t) {
    Faces& f = edges_[key];
    if (f.count < 2) f.t[f.count] = t;
    f.count = std::min(f.count + 1, 3);
  }
  void replace(std::uint64_t key, std::uint32_t from, std::uint32_t to) {
    Faces& f = edges_.at(key);
    for (std::uint32_t& t : f.t)
      if (t == from) t = to;
  }
  std::uint32_t opposite(std::uint32_t t, std::uint32_t u, std::uint32_t v) const {
    for (const std::uint32_t i : mesh_.triangles[t])
      if (i != u && i != v) return i;
    return u;
  }
  // Triangle t rotated to start at vertex a.
  Triangle from(std::uint32_t t, std::uint32_t a) const {
    Triangle tri = mesh_.triangles[t];
    while (tri[0] != a) std::rotate(tri.begin(), tri.begin() + 1, tri.end());
    return tri;
  }
  // How far a triangle's normal is from the normals of its vertices that are not feature
  // vertices (infinite when it is degenerate or faces against one of them).
  double deviation(const Triangle& tri) const {
    const Vec3 n = triangle_normal(vec(mesh_.vertices[tri[0]]), vec(mesh_.vertices[tri[1]]),
                                   vec(mesh_.vertices[tri[2]]));
    const double length = n.norm();
    if (!(length > 0)) return std::numeric_limits<double>::infinity();
    double d = 0;
    for (const std::uint32_t i : tri) {
      if (feature_[i]) continue;
      const double c = n.dot(vec(mesh_.normals[i])) / length;
      if (!(c > 0)) return std::numeric_limits<double>::infinity();
      d += 1 - c;
    }
    return d;
  }

  bool try_flip(std::uint64_t key) {
    const auto it = edges_.find(key);
    if (it == edges_.end() || it->second.count != 2) return false;
    const std::uint32_t t1 = it->second.t[0], t2 = it->second.t[1];
    const std::uint32_t p = std::uint32_t(key >> 32), q = std::uint32_t(key);
    const std::uint32_t a = opposite(t1, p, q), b = opposite(t2, p, q);
    if (a == b || !feature_[a] || !feature_[b] || edges_.count(edge_key(a, b))) return false;
    const Triangle one = from(t1, a);  // (A, u, v)
    const std::uint32_t u = one[1], v = one[2];
    const Triangle two = from(t2, b);              // (B, v, u)
    if (two[1] != v || two[2] != u) return false;  // inconsistent winding: leave it
    const Triangle one_new{a, u, b}, two_new{b, v, a};
    const double before = deviation(one) + deviation(two);
    const double after = deviation(one_new) + deviation(two_new);
    if (!(after < before - 1e-9)) return false;
    mesh_.triangles[t1] = one_new;
    mesh_.triangles[t2] = two_new;
    edges_.erase(it);
    edges_[edge_key(a, b)] = Faces{{t1, t2}, 2};
    replace(edge_key(u, b), t2, t1);
    replace(edge_key(v, a), t1, t2);
    return true;
  }

  io::TriangleMesh& mesh_;
  std::span<const std::uint8_t> feature_;
  std::unordered_map<std::uint64_t, Faces> edges_;
};

}  // namespace

std::size_t flip_crease_edges(io::TriangleMesh& mesh, std::span<const std::uint8_t> feature) {
  CreaseFlipper flipper(mesh, feature);
  std::size_t flips = 0;
  constexpr int kPasses = 3;  // a flip can make a neighbouring one worthwhile
  for (int pass = 0; pass < kPasses; ++pass) {
    const std::size_t made = flipper.pass();
    flips += made;
    if (made == 0) break;
  }
  return flips;
}

}  // namespace quadrics::mesh::detail
