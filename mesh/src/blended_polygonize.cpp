// Marching tetrahedra of the blended surface (core::Blend through CellSet) on one global grid.
//
// The grid: spacing step = the root box's longest extent / resolution on every axis, vertex i
// on axis a at root.lo[a] + (i - 1/2) * step: no vertex on the root's faces, where a solid's
// flat sides lie when they touch its bounding box (vertices there make degenerate triangles and
// creases that cannot be sharpened). It is never allocated whole: it is cut into blocks of
// kBlock^3 cubes, and only the blocks meeting a (non-empty) cell's box are visited, each with
// the list of cells within a step of it (the point location of its vertices and edge points).
// A block on which every weighing cell keeps one strict sign (surface_free) has no surface and
// is skipped: on the bunny at resolution 512, most of the grid. Another block evaluates f once at
// each of its vertices inside some cell's box (vertices on a face shared by two blocks are
// evaluated by both, with identical bits), and at the vertices in no box but within a step of one
// the extension (f at the nearest point of the nearest box: a function of the point alone, as the
// nearest box is among the block's cells in every block), splits every cube into the 6 Kuhn
// tetrahedra and triangulates the tetrahedra whose four vertices are defined. Blocks run in
// parallel, each into its own vertex and triangle lists, and are concatenated in block order; a
// vertex on an edge lying in a block face is looked up by the edge's global key, so a block reuses
// the vertex an earlier block made for it. Every vertex is a function of its grid edge alone, so
// the output does not depend on the thread count.
//
// Limits: time is proportional to the grid vertices of the blocks the surface may cross plus
// the surface vertices (each root: up to kRootSteps evaluations); memory to the visited blocks
// (a (block, cell) pair per block near a cell's box: a huge cell on a fine grid costs
// (its extent / (kBlock * step))^3 pairs), the output, a map of the vertices on block faces
// and O(kBlock^3) scratch per running block (about 0.2 MB). Indices are 64-bit: any
// resolution the options allow fits.
#include "blended_polygonize.hpp"

#include "crease.hpp"
#include "quadric_core/box_sign.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <optional>
#include <span>
#include <unordered_map>
#include <utility>
#include <vector>

namespace quadrics::mesh::detail {
namespace {

// Kuhn triangulation of the unit cube (as the per-leaf polygonizer's): for each permutation
// (a, b, c) of the axes the tetrahedron 0 -> e_a -> e_a + e_b -> (1,1,1). Corner index =
// x + 2y + 4z. The corners of one tetrahedron form a chain (each corner's bits contain the
// previous one's), so each of its edges runs from a lower grid vertex by a direction in
// {0, 1}^3: the bits the two corners differ in.
constexpr int kTets[6][4] = {{0, 1, 3, 7}, {0, 1, 5, 7}, {0, 2, 3, 7},
                             {0, 2, 6, 7}, {0, 4, 5, 7}, {0, 4, 6, 7}};
constexpr int kBlock = 16;      // grid cubes per block along each axis
constexpr int kRootSteps = 32;  // Illinois steps on an edge (fewer when the bracket stops moving)
constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
constexpr std::uint64_t kNotShared = std::numeric_limits<std::uint64_t>::max();

// f outside the root box: outside (> 0), so a sheet leaving the box closes on its face, as the
// tracer caps it there (core::Blend).
constexpr double kOutside = 1.0;

struct Grid {
  Box3 root;
  Vec3 lo;
  double step = 1;
  std::int64_t cubes[3] = {1, 1, 1};   // vertices 0 .. cubes[a] on axis a
  std::int64_t blocks[3] = {1, 1, 1};  // ceil(cubes / kBlock)

  double coord(int a, std::int64_t i) const { return lo[a] + double(i) * step; }
  // The first vertex index on axis a whose coordinate is >= x (cubes + 1 when none).
  std::int64_t first_at_or_above(int a, double x) const {
    const double g = std::ceil((x - lo[a]) / step);
    std::int64_t i = std::int64_t(std::clamp(g, 0.0, double(cubes[a] + 1)));
    while (i > 0 && coord(a, i - 1) >= x) --i;
    while (i <= cubes[a] && coord(a, i) < x) ++i;
    return i;
  }
  // The last vertex index on axis a whose coordinate is <= x (-1 when none).
  std::int64_t last_at_or_below(int a, double x) const {
    const double g = std::floor((x - lo[a]) / step);
    std::int64_t i = std::int64_t(std::clamp(g, -1.0, double(cubes[a])));
    while (i < cubes[a] && coord(a, i + 1) <= x) ++i;
    while (i >= 0 && coord(a, i) > x) --i;
    return i;
  }
  std::uint64_t block_id(const std::int64_t (&b)[3]) const {
    return std::uint64_t((b[2] * blocks[1] + b[1]) * blocks[0] + b[0]);
  }
  // Global key of the grid edge from vertex (i, j, k) along direction bits d (1..7).
  std::uint64_t edge_key(std::int64_t i, std::int64_t j, std::int64_t k, int d) const {
    const std::uint64_t v = std::uint64_t((k * (cubes[1] + 1) + j) * (cubes[0] + 1) + i);
    return v * 8 + std::uint64_t(d);
  }
};

// One layer of vertices beyond the root box on every side (outside: kOutside), half a step out,
// so that the surface closes where it meets the box's faces.
Grid make_grid(const Box3& root, int resolution) {
  Grid g;
  g.root = root;
  const double longest = root.extent(root.longest_axis());
  g.step = longest > 0 ? longest / resolution : 1.0;
  for (int a = 0; a < 3; ++a) g.lo[a] = root.lo[a] - 0.5 * g.step;
  for (int a = 0; a < 3; ++a) {
    std::int64_t n = std::max<std::int64_t>(1, std::int64_t(std::ceil(root.extent(a) / g.step)));
    while (g.coord(a, n) <= root.hi[a]) ++n;  // the first vertex beyond the root's face
    g.cubes[a] = n;
    g.blocks[a] = (n + kBlock - 1) / kBlock;
  }
  return g;
}

// One block's part of the mesh: vertices in the normalized frame, unit normals, for vertices on
// an edge in a block face the edge's global key (else kNotShared), which vertices are crease
// vertices (1) rather than on a grid edge (0), triangles in local indices.
struct BlockMesh {
  std::vector<Vec3> positions, normals;
  std::vector<std::uint64_t> keys;
  std::vector<std::uint8_t> features;
  std::vector<Triangle> triangles;
};

class BlockMesher {
 public:
  // `cells`: ascending indices of every cell whose box is within a step of one of the block's
  // cubes.
  // `crease_cos`: the cosine of the crease angle (above 1: no creases).
  BlockMesher(const core::CellSet& set, const Grid& grid, const std::int64_t (&block)[3],
              std::span<const std::uint32_t> cells, double crease_cos)
      : set_(set), grid_(grid), cells_(cells), crease_cos_(crease_cos) {
    for (int a = 0; a < 3; ++a) {
      o_[a] = block[a] * kBlock;
      m_[a] = int(std::min<std::int64_t>(kBlock, grid.cubes[a] - o_[a])) + 1;
    }
  }

  BlockMesh run() {
    sample();
    edges_.assign(std::size_t(m_[0]) * m_[1] * m_[2] * 7, kNone);
    if (crease_cos_ <= 1) patches_.assign(std::size_t(m_[0] - 1) * (m_[1] - 1) * (m_[2] - 1), {});
    for (int k = 0; k + 1 < m_[2]; ++k)
      for (int j = 0; j + 1 < m_[1]; ++j)
        for (int i = 0; i + 1 < m_[0]; ++i) cube(i, j, k);
    if (crease_cos_ <= 1) sharpen();
    return std::move(out_);
  }

 private:
  std::size_t index(int i, int j, int k) const {
    return (std::size_t(k) * m_[1] + j) * m_[0] + std::size_t(i);
  }
  void coords(std::size_t idx, int (&c)[3]) const {
    c[0] = int(idx % m_[0]);
    c[1] = int((idx / m_[0]) % m_[1]);
    c[2] = int(idx / (std::size_t(m_[0]) * m_[1]));
  }
  Vec3 position(const int (&c)[3]) const {
    return {grid_.coord(0, o_[0] + c[0]), grid_.coord(1, o_[1] + c[1]),
            grid_.coord(2, o_[2] + c[2])};
  }

  // The grid vertex range [lo, hi] (local indices, clamped to the block; empty when lo > hi)
  // of the vertices in `box`, grown by `grow` vertices on each side.
  bool vertex_range(const Box3& box, int grow, int (&lo)[3], int (&hi)[3]) const {
    bool any = true;
    for (int a = 0; a < 3; ++a) {
      lo[a] = int(std::max<std::int64_t>(grid_.first_at_or_above(a, box.lo[a]) - grow - o_[a], 0));
      hi[a] = int(
          std::min<std::int64_t>(grid_.last_at_or_below(a, box.hi[a]) + grow - o_[a], m_[a] - 1));
      any = any && lo[a] <= hi[a];
    }
    return any;
  }

  // Each vertex's first cell (in index order) whose closed box holds it, then f there. A
  // vertex in no cell's box gets the extension (near) when some cell is within a step.
  void sample() {
    const std::size_t n = std::size_t(m_[0]) * m_[1] * m_[2];
    owner_.assign(n, kNone);
    values_.assign(n, std::numeric_limits<double>::quiet_NaN());
    int lo[3], hi[3];
    for (const std::uint32_t c : cells_) {
      if (!vertex_range(set_[c].surface.box, 0, lo, hi)) continue;
      for (int k = lo[2]; k <= hi[2]; ++k)
        for (int j = lo[1]; j <= hi[1]; ++j)
          for (int i = lo[0]; i <= hi[0]; ++i) {
            std::uint32_t& o = owner_[index(i, j, k)];
            if (o == kNone) o = c;
          }
    }
    // The nearest cell of the vertices in no box: every cell within a step of such a vertex
    // has it in its vertex range grown by 2 (1, and 1 for rounding).
    std::vector<std::uint32_t> near(n, kNone);
    std::vector<double> distance(n, std::numeric_limits<double>::infinity());
    for (const std::uint32_t c : cells_) {
      const Box3& box = set_[c].surface.box;
      if (!vertex_range(box, 2, lo, hi)) continue;
      for (int k = lo[2]; k <= hi[2]; ++k)
        for (int j = lo[1]; j <= hi[1]; ++j)
          for (int i = lo[0]; i <= hi[0]; ++i) {
            const std::size_t idx = index(i, j, k);
            if (owner_[idx] != kNone) continue;
            const int v[3] = {i, j, k};
            const double d = near_distance(box, position(v));
            if (d < distance[idx]) distance[idx] = d, near[idx] = c;  // ties: the lowest index
          }
    }
    for (std::size_t idx = 0; idx < n; ++idx) {
      int v[3];
      coords(idx, v);
      const Vec3 p = position(v);
      if (owner_[idx] != kNone)
        values_[idx] = set_.value(owner_[idx], p);
      else if (!grid_.root.contains(p))
        values_[idx] = kOutside;
      else if (near[idx] != kNone)
        values_[idx] = set_.value(near[idx], clamp(set_[near[idx]].surface.box, p));
    }
  }

  // The squared distance from p to the box when the box meets the cube [p - step, p + step]
  // (per axis), else infinity.
  double near_distance(const Box3& box, const Vec3& p) const {
    double d = 0;
    for (int a = 0; a < 3; ++a) {
      if (box.lo[a] > p[a] + grid_.step || box.hi[a] < p[a] - grid_.step)
        return std::numeric_limits<double>::infinity();
      const double x = std::clamp(p[a], box.lo[a], box.hi[a]) - p[a];
      d += x * x;
    }
    return d;
  }
  static Vec3 clamp(const Box3& box, const Vec3& p) {
    return {std::clamp(p[0], box.lo[0], box.hi[0]), std::clamp(p[1], box.lo[1], box.hi[1]),
            std::clamp(p[2], box.lo[2], box.hi[2])};
  }

  // Where f (or its extension) at p is evaluated: a cell whose closed box holds p (one of the
  // hints, else the first of the block's cells) and p; else the nearest cell within a step
  // (lowest index on ties) and p clamped to its box; cell kNone when there is none.
  struct Where {
    std::uint32_t cell = kNone;
    Vec3 at = Vec3::Zero();
  };
  Where locate(const Vec3& p, std::uint32_t hint_a, std::uint32_t hint_b) const {
    if (hint_a != kNone && set_[hint_a].surface.box.contains(p)) return {hint_a, p};
    if (hint_b != kNone && set_[hint_b].surface.box.contains(p)) return {hint_b, p};
    for (const std::uint32_t c : cells_)
      if (set_[c].surface.box.contains(p)) return {c, p};
    Where w;
    double best = std::numeric_limits<double>::infinity();
    for (const std::uint32_t c : cells_) {
      const double d = near_distance(set_[c].surface.box, p);
      if (d < best) best = d, w.cell = c;
    }
    if (w.cell != kNone) w.at = clamp(set_[w.cell].surface.box, p);
    return w;
  }

  // Where the edge from pa to pb crosses the root box's face, if one end is outside it: the
  // edge parameter, the face's axis and outward sign, whether the inside end is pa.
  struct Cap {
    double t = 0;
    int axis = -1, sign = 0;
    bool from_a = true;
  };
  Cap leaving_root(const Vec3& pa, const Vec3& pb) const {
    const bool a_in = grid_.root.contains(pa), b_in = grid_.root.contains(pb);
    Cap cap;
    if (a_in == b_in) return cap;
    cap.from_a = a_in;
    const Vec3& in = a_in ? pa : pb;
    const Vec3& out = a_in ? pb : pa;
    double first = 2;  // the first face crossed from the inside end, as a fraction of the edge
    for (int ax = 0; ax < 3; ++ax) {
      const int sign = out[ax] > grid_.root.hi[ax] ? 1 : out[ax] < grid_.root.lo[ax] ? -1 : 0;
      if (sign == 0) continue;
      const double face = sign > 0 ? grid_.root.hi[ax] : grid_.root.lo[ax];
      const double s = (face - in[ax]) / (out[ax] - in[ax]);
      if (s < first) first = s, cap.axis = ax, cap.sign = sign;
    }
    cap.t = a_in ? first : 1 - first;
    return cap;
  }

  // The surface vertex on the grid edge from local vertex `a` (corner code ca) to `b` (cb),
  // whose values have opposite signs.
  std::uint32_t edge_vertex(std::size_t a, int ca, std::size_t b, int cb) {
    if (a > b) std::swap(a, b), std::swap(ca, cb);  // from the lower grid vertex
    const int d = ca ^ cb;
    std::uint32_t& slot = edges_[a * 7 + std::size_t(d - 1)];
    if (slot != kNone) return slot;
    int c[3];
    coords(a, c);
    const Vec3 pa = position(c);
    const int cu[3] = {c[0] + (d & 1), c[1] + ((d >> 1) & 1), c[2] + (d >> 2)};
    const Vec3 pb = position(cu);
    auto point = [&](double t) {
      return Vec3{pa[0] + t * (pb[0] - pa[0]), pa[1] + t * (pb[1] - pa[1]),
                  pa[2] + t * (pb[2] - pa[2])};
    };
    double t0 = 0, f0 = values_[a], t1 = 1, f1 = values_[b], t = 0;
    // An edge leaving the root box: f jumps to kOutside at the root's face, so the vertex is on
    // the face (the cap, with the face's normal) when f is still inside there, else f's root
    // before the face (f is continuous on that part).
    const Cap cap = leaving_root(pa, pb);
    bool exact = false;
    if (cap.axis >= 0) {
      const Vec3 pc = clamp(grid_.root, point(cap.t));
      if (const Where w = locate(pc, owner_[a], owner_[b]); w.cell != kNone) {
        const double fc = set_.value(w.cell, w.at);
        if (fc <= 0)
          t = cap.t, exact = true;
        else
          (cap.from_a ? t1 : t0) = cap.t, (cap.from_a ? f1 : f0) = fc;
      }
    }
    // Illinois (regula falsi, halving the value kept twice): a function of the edge's end
    // points alone, as f is of the point alone.
    int kept = 0;  // -1: t0 kept last step, +1: t1 kept
    for (int step = 0; step < kRootSteps && !exact; ++step) {
      t = (t0 * f1 - t1 * f0) / (f1 - f0);
      if (!(t > t0 && t < t1)) break;  // the bracket no longer moves
      const Vec3 p = point(t);
      const Where w = locate(p, owner_[a], owner_[b]);
      const bool outside = !grid_.root.contains(p);
      if (w.cell == kNone && !outside) break;  // a gap between cells: keep the bracket
      const double ft = outside ? kOutside : set_.value(w.cell, w.at);
      if (ft == 0) {
        exact = true;
        break;
      }
      if ((ft < 0) == (f0 < 0)) {
        t0 = t, f0 = ft;
        if (kept == 1) f1 *= 0.5;
        kept = 1;
      } else {
        t1 = t, f1 = ft;
        if (kept == -1) f0 *= 0.5;
        kept = -1;
      }
    }
    // The last interpolation, kept in the bracket (it stops moving when one end has converged
    // to the root while the other lags behind: that end is the root).
    if (!exact) t = std::clamp((t0 * f1 - t1 * f0) / (f1 - f0), t0, t1);
    const Vec3 p = point(t);
    Where w = locate(p, owner_[a], owner_[b]);
    if (w.cell == kNone) w = locate(pa, owner_[a], kNone);  // defined: a has a value
    Vec3 g = w.cell == kNone ? Vec3::Zero() : set_.gradient(w.cell, w.at);
    if (cap.axis >= 0 && t == cap.t) g = Vec3::Zero(), g[cap.axis] = cap.sign;
    const double len = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
    const double inv = len > 0 ? 1 / len : 0;
    // On a block face: other blocks may hold the edge too.
    bool shared = false;
    for (int ax = 0; ax < 3; ++ax)
      shared = shared || (((d >> ax) & 1) == 0 && (c[ax] == 0 || c[ax] == m_[ax] - 1));
    slot = std::uint32_t(out_.positions.size());
    out_.positions.push_back(p);
    out_.normals.push_back({g[0] * inv, g[1] * inv, g[2] * inv});
    out_.keys.push_back(shared ? grid_.edge_key(o_[0] + c[0], o_[1] + c[1], o_[2] + c[2], d)
                               : kNotShared);
    out_.features.push_back(0);
    return slot;
  }

  void cube(int i, int j, int k) {
    std::size_t corner[8];
    int defined = 0, inside = 0;
    for (int c = 0; c < 8; ++c) {
      corner[c] = index(i + (c & 1), j + ((c >> 1) & 1), k + (c >> 2));
      const double v = values_[corner[c]];
      defined += !std::isnan(v);
      inside += v < 0;
    }
    if (defined == 8 && (inside == 0 || inside == 8)) return;
    const std::size_t first = out_.triangles.size();
    for (const auto& tet : kTets) {
      bool ok = true;
      for (int t = 0; t < 4; ++t) ok = ok && !std::isnan(values_[corner[tet[t]]]);
      if (ok) tetrahedron(corner, tet);  // tetrahedra touching an undefined vertex: no surface
    }
    if (crease_cos_ > 1) return;  // creases off: no patch is sharpened
    Patch& patch = patches_[cube_index(i, j, k)];
    patch.first = first;
    patch.count = out_.triangles.size() - first;
    patch.near_feature = near_feature(corner);
  }

  // Some corner of the cube lies in a sharp-feature cell.
  bool near_feature(const std::size_t (&corner)[8]) const {
    for (const std::size_t c : corner)
      if (owner_[c] != kNone && set_[owner_[c]].surface.has_sheets()) return true;
    return false;
  }

  std::size_t cube_index(int i, int j, int k) const {
    return (std::size_t(k) * (m_[1] - 1) + j) * (m_[0] - 1) + std::size_t(i);
  }

  // Each cube's patch near a feature cell as a fan around its crease vertex, when it has one
  // (crease_fan), then the triangles rebuilt in cube order. A patch whose own normals do not
  // spread (the crease only clips the cube, all its vertices on one sheet) is tried again with
  // the planes of its neighbouring cubes' vertices too (within the block), when one of them
  // spreads: most cubes the crease line crosses then get a vertex on it and the chain of
  // flipped edges along it has fewer gaps (an oblique crease passing close to a grid edge still
  // keeps a cut of about a step there: README, known limitations).
  void sharpen() {
    std::vector<std::optional<CreaseFan>> fans(patches_.size());
    std::vector<std::uint8_t> spread(patches_.size(), 0);
    auto own = [&](const Patch& patch) {
      return std::span<const Triangle>(out_.triangles.data() + patch.first, patch.count);
    };
    auto box = [&](int i, int j, int k) {
      const int lo[3] = {i, j, k}, hi[3] = {i + 1, j + 1, k + 1};
      return Box3(position(lo), position(hi));
    };
    for (int k = 0; k + 1 < m_[2]; ++k)
      for (int j = 0; j + 1 < m_[1]; ++j)
        for (int i = 0; i + 1 < m_[0]; ++i) {
          const std::size_t c = cube_index(i, j, k);
          const Patch& patch = patches_[c];
          if (!patch.near_feature || patch.count < 2) continue;
          spread[c] = patch_normals_spread(own(patch), out_.normals, crease_cos_);
          if (spread[c])
            fans[c] =
                crease_fan(own(patch), {}, out_.positions, out_.normals, box(i, j, k), crease_cos_);
        }
    // Cubes beside a spread one, with their neighbours' planes.
    std::vector<std::uint32_t> planes;
    for (int k = 0; k + 1 < m_[2]; ++k)
      for (int j = 0; j + 1 < m_[1]; ++j)
        for (int i = 0; i + 1 < m_[0]; ++i) {
          const std::size_t c = cube_index(i, j, k);
          const Patch& patch = patches_[c];
          if (!patch.near_feature || patch.count < 2 || fans[c]) continue;
          planes.clear();
          bool beside_spread = false;
          for (int dk = -1; dk <= 1; ++dk)
            for (int dj = -1; dj <= 1; ++dj)
              for (int di = -1; di <= 1; ++di) {
                const int n[3] = {i + di, j + dj, k + dk};
                if ((di == 0 && dj == 0 && dk == 0) || n[0] < 0 || n[1] < 0 || n[2] < 0 ||
                    n[0] + 1 >= m_[0] || n[1] + 1 >= m_[1] || n[2] + 1 >= m_[2])
                  continue;
                const std::size_t nc = cube_index(n[0], n[1], n[2]);
                beside_spread = beside_spread || spread[nc];
                const Patch& other = patches_[nc];
                for (std::size_t t = other.first; t < other.first + other.count; ++t)
                  for (const std::uint32_t v : out_.triangles[t]) planes.push_back(v);
              }
          if (beside_spread)
            fans[c] = crease_fan(own(patch), planes, out_.positions, out_.normals, box(i, j, k),
                                 crease_cos_);
        }
    std::vector<Triangle> triangles;
    triangles.reserve(out_.triangles.size());
    for (std::size_t c = 0; c < patches_.size(); ++c) {
      const Patch& patch = patches_[c];
      if (!fans[c]) {
        triangles.insert(triangles.end(), out_.triangles.begin() + std::ptrdiff_t(patch.first),
                         out_.triangles.begin() + std::ptrdiff_t(patch.first + patch.count));
        continue;
      }
      const auto x = std::uint32_t(out_.positions.size());
      out_.positions.push_back(fans[c]->position);
      out_.normals.push_back(fans[c]->normal);
      out_.keys.push_back(kNotShared);
      out_.features.push_back(1);
      for (const auto& [u, v] : fans[c]->boundary) triangles.push_back({x, u, v});
    }
    out_.triangles = std::move(triangles);
  }

  // As the per-leaf polygonizer's: winding from the orientation of the grid corners.
  void tetrahedron(const std::size_t (&corner)[8], const int (&tet)[4]) {
    int in[4], out[4];  // corner codes
    int ni = 0, no = 0;
    for (const int c : tet) (values_[corner[c]] < 0 ? in[ni++] : out[no++]) = c;
    if (ni == 0 || no == 0) return;
    auto vertex = [&](int a, int b) { return edge_vertex(corner[a], a, corner[b], b); };
    if (ni == 1 || no == 1) {
      const int apex = ni == 1 ? in[0] : out[0];
      const int* o = ni == 1 ? out : in;
      const bool away_is_out = ni == 1;
      const bool positive = orientation(apex, o[0], o[1], o[2]) > 0;
      triangle(vertex(apex, o[0]), vertex(apex, o[1]), vertex(apex, o[2]), positive != away_is_out);
      return;
    }
    const int p = in[0], q = in[1], r = out[0], s = out[1];
    const bool flip = orientation(p, q, r, s) < 0;
    const std::uint32_t pr = vertex(p, r), ps = vertex(p, s), qs = vertex(q, s), qr = vertex(q, r);
    triangle(pr, ps, qs, flip);
    triangle(pr, qs, qr, flip);
  }

  void triangle(std::uint32_t a, std::uint32_t b, std::uint32_t c, bool flip) {
    if (flip) std::swap(b, c);
    out_.triangles.push_back({a, b, c});
  }

  // det(b - a, c - a, d - a) of unit-cube corners (codes): the sign of the grid corners' one.
  static int orientation(int a, int b, int c, int d) {
    auto axis = [](int code, int ax) { return (code >> ax) & 1; };
    int u[3], v[3], w[3];
    for (int ax = 0; ax < 3; ++ax) {
      u[ax] = axis(b, ax) - axis(a, ax);
      v[ax] = axis(c, ax) - axis(a, ax);
      w[ax] = axis(d, ax) - axis(a, ax);
    }
    return u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) +
           u[2] * (v[0] * w[1] - v[1] * w[0]);
  }

  const core::CellSet& set_;
  const Grid& grid_;
  std::span<const std::uint32_t> cells_;
  double crease_cos_;
  std::int64_t o_[3];  // global index of the block's first vertex
  int m_[3];           // vertices along each axis
  std::vector<std::uint32_t> owner_;
  std::vector<double> values_;
  std::vector<std::uint32_t> edges_;  // (lower vertex, direction - 1) -> local vertex
  struct Patch {                      // a cube's triangles in out_.triangles
    std::size_t first = 0, count = 0;
    bool near_feature = false;
  };
  std::vector<Patch> patches_;  // per cube (cube_index)
  BlockMesh out_;
};

// No surface can cross the block: every cell weighing on it, grown by a step (where its
// vertices' extension and its edges read f), keeps one strict sign there
// (core::blend_sign_on_box over the block's cells, which tile that region of the root), and f
// is not negative where the block reaches the root's faces (a cap there). Such a block (deep
// inside or outside, most of the grid) is not sampled.
bool surface_free(const core::CellSet& set, const Grid& grid, const std::int64_t (&block)[3],
                  std::span<const std::uint32_t> cells) {
  Vec3 lo, hi;
  for (int a = 0; a < 3; ++a) {
    lo[a] = grid.coord(a, block[a] * kBlock) - grid.step;
    hi[a] =
        grid.coord(a, std::min<std::int64_t>((block[a] + 1) * kBlock, grid.cubes[a])) + grid.step;
  }
  int common = 0;
  for (const std::uint32_t c : cells) {
    const core::BlendSign sign = core::blend_sign_on_box(*set.blend(), set.cells(), c, lo, hi);
    if (sign == core::BlendSign::MayVanish) return false;
    if (sign == core::BlendSign::Unweighted) continue;
    const int s = sign == core::BlendSign::Positive ? 1 : -1;
    if (common != 0 && s != common) return false;
    common = s;
  }
  if (common < 0)
    for (int a = 0; a < 3; ++a)
      if (lo[a] <= grid.root.lo[a] || hi[a] >= grid.root.hi[a]) return false;
  return true;
}

}  // namespace

io::TriangleMesh polygonize_blended(const core::CellSet& set, const Box3& root,
                                    const PolygonizeOptions& options) {
  const Grid grid = make_grid(root, options.resolution);
  const double crease_cos =
      options.crease_angle > 0 ? std::cos(options.crease_angle * std::numbers::pi / 180) : 2.0;
  // (block, cell) for every block holding a cube within a step of the cell's closed box.
  std::vector<std::pair<std::uint64_t, std::uint32_t>> pairs;
  for (std::uint32_t c = 0; c < set.size(); ++c) {
    const Box3& box = set[c].surface.box;
    std::int64_t lo[3], hi[3];
    bool any = true;
    for (int a = 0; a < 3; ++a) {
      // Cubes [v - 1, v] meet the box for v from its first vertex to its last (a box between
      // two grid planes meets the one cube between them).
      const std::int64_t first =
          std::max<std::int64_t>(grid.first_at_or_above(a, box.lo[a]) - 1, 0);
      const std::int64_t last =
          std::min<std::int64_t>(grid.last_at_or_below(a, box.hi[a]), grid.cubes[a] - 1);
      lo[a] = first / kBlock;
      hi[a] = last / kBlock;
      any = any && first <= last;
    }
    if (!any) continue;
    std::int64_t b[3];
    for (b[2] = lo[2]; b[2] <= hi[2]; ++b[2])
      for (b[1] = lo[1]; b[1] <= hi[1]; ++b[1])
        for (b[0] = lo[0]; b[0] <= hi[0]; ++b[0]) pairs.emplace_back(grid.block_id(b), c);
  }
  std::sort(pairs.begin(), pairs.end());
  std::vector<std::uint32_t> cell_ids(pairs.size());
  std::vector<std::pair<std::uint64_t, std::size_t>> blocks;  // block id, first pair
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    cell_ids[i] = pairs[i].second;
    if (i == 0 || pairs[i].first != pairs[i - 1].first) blocks.emplace_back(pairs[i].first, i);
  }
  pairs = {};
  blocks.emplace_back(0, cell_ids.size());  // sentinel

  std::vector<BlockMesh> parts(blocks.size() - 1);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, parts.size(), 1), [&](const auto& range) {
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      std::uint64_t id = blocks[i].first;
      std::int64_t b[3];
      for (int a = 0; a < 3; ++a) {
        b[a] = std::int64_t(id % std::uint64_t(grid.blocks[a]));
        id /= std::uint64_t(grid.blocks[a]);
      }
      const std::span<const std::uint32_t> cells(cell_ids.data() + blocks[i].second,
                                                 blocks[i + 1].second - blocks[i].second);
      if (!surface_free(set, grid, b, cells))
        parts[i] = BlockMesher(set, grid, b, cells, crease_cos).run();
    }
  });

  // Concatenate in block order; a shared edge's vertex is the first block's. Vertices no
  // triangle uses (inside a cube whose patch became a crease fan) are dropped.
  io::TriangleMesh mesh;
  std::vector<std::uint8_t> features;
  std::unordered_map<std::uint64_t, std::uint32_t> shared;
  std::vector<std::uint32_t> remap;
  std::vector<std::uint8_t> used;
  for (BlockMesh& part : parts) {
    remap.resize(part.positions.size());
    used.assign(part.positions.size(), 0);
    for (const auto& t : part.triangles)
      for (const std::uint32_t v : t) used[v] = 1;
    for (std::size_t v = 0; v < part.positions.size(); ++v) {
      if (!used[v]) continue;
      const auto id = std::uint32_t(mesh.vertices.size());
      if (part.keys[v] != kNotShared) {
        const auto [it, inserted] = shared.try_emplace(part.keys[v], id);
        if (!inserted) {
          remap[v] = it->second;
          continue;
        }
      }
      remap[v] = id;
      const Vec3 p = set.transform().to_input(part.positions[v]);
      mesh.vertices.push_back({float(p[0]), float(p[1]), float(p[2])});
      const Vec3& n = part.normals[v];
      mesh.normals.push_back({float(n[0]), float(n[1]), float(n[2])});
      features.push_back(part.features[v]);
    }
    for (const auto& t : part.triangles)
      mesh.triangles.push_back({remap[t[0]], remap[t[1]], remap[t[2]]});
    part = {};
  }
  if (crease_cos <= 1) flip_crease_edges(mesh, features);
  return mesh;
}

}  // namespace quadrics::mesh::detail
