#pragma once
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>

#include "quadric_core/quadric.hpp"
#include "quadric_core/vecmath.hpp"

namespace quadrics::core {

// How a sharp-feature cell combines two of its sheets: max is the CSG intersection of their
// insides (F < 0), min their union.
enum class SheetOp : std::uint8_t { Max = 0, Min = 1 };

// Sheets per cell at most: a smooth cell has one; an edge two; a corner three or four (a
// pyramid's apex).
inline constexpr int kMaxSheets = 4;

// A clipped quadric: the zero set of `quadric` (in `frame`'s local coordinates) restricted to
// `box` (the model's normalized coordinates), and what kind of fit it is. Tree nodes and leaf
// cells both hold one; the ray kernel, the polygonizer and the blenders read it. Also the result
// of a fit, whose box is the cell it was fitted for.
//
// A sharp-feature cell (MPU's edge and corner functions) has sheet_count > 1 quadrics, all in
// the one frame: `quadric` is sheet 0, `more` the others, and
//   F = outer(F_0, inner(F_1, ..., F_{n-1}))
// with each op max or min (for two sheets only `outer` counts). Every sheet is scaled like a
// single fit's (|grad F| ~ 1 on its points), so F is roughly a signed distance whichever sheet
// is active, and the zero set keeps its crease.
struct ClippedQuadric {
  Box3 box;
  LocalFrame frame;
  Quadric quadric;
  CellKind kind = CellKind::Empty;
  std::uint8_t sheet_count = 1;
  SheetOp outer = SheetOp::Max, inner = SheetOp::Max;
  std::array<Quadric, kMaxSheets - 1> more{};

  bool has_sheets() const { return sheet_count > 1; }
  const Quadric& sheet(int s) const { return s == 0 ? quadric : more[std::size_t(s - 1)]; }
  Quadric& sheet(int s) { return s == 0 ? quadric : more[std::size_t(s - 1)]; }

  // The combination of per-sheet values (doubles, lane vectors or -1/0/+1 signs: max and min
  // of strict signs are the combined function's strict sign), as F combines its sheets.
  template <class T>
  T combine(const T* v) const {
    if (sheet_count == 1) return v[0];
    T in = v[1];
    for (int s = 2; s < sheet_count; ++s) in = apply(inner, in, v[s]);
    return apply(outer, v[0], in);
  }
  template <class T>
  static T apply(SheetOp op, T a, T b) {
    return op == SheetOp::Max ? (a < b ? b : a) : (b < a ? b : a);  // std::max, std::min
  }
  // The sheet whose value F takes, given every sheet's value at one point (the first, on a tie).
  int active_of(const double* v) const {
    const double f = combine(v);
    for (int s = 0; s < sheet_count; ++s)
      if (v[s] == f) return s;
    return 0;
  }
  // The sheet that F equals at local point x.
  int active_sheet(const Vec3& x) const {
    if (sheet_count == 1) return 0;
    double v[kMaxSheets] = {};
    for (int s = 0; s < sheet_count; ++s) v[s] = sheet(s).eval(x);
    return active_of(v);
  }

  // F at local point x.
  double eval_local(const Vec3& x) const {
    if (sheet_count == 1) return quadric.eval(x);
    double v[kMaxSheets] = {};
    for (int s = 0; s < sheet_count; ++s) v[s] = sheet(s).eval(x);
    return combine(v);
  }
  // grad F at local point x, in local coordinates (the active sheet's).
  Vec3 local_gradient(const Vec3& x) const { return sheet(active_sheet(x)).gradient(x); }

  // F at point p of the normalized frame. The one place where F, grad F and the Taubin
  // distance in model coordinates are derived from the local quadric.
  double eval(const Vec3& p) const { return eval_local(frame.to_local(p)); }
  // grad F with respect to the normalized coordinates (the local gradient times inv_scale).
  Vec3 gradient(const Vec3& p) const {
    const Vec3 g = local_gradient(frame.to_local(p));
    return {g[0] * frame.inv_scale, g[1] * frame.inv_scale, g[2] * frame.inv_scale};
  }
  // Taubin distance |F| / |grad F| of p, in normalized units: the first-order distance to the
  // zero set (of the active sheet, on a feature cell). Finite: where the gradient vanishes but
  // F does not it is huge (1e30).
  double taubin_distance(const Vec3& p) const {
    constexpr double kHuge = 1e30;
    const Vec3 x = frame.to_local(p);
    const Quadric& q = sheet(active_sheet(x));
    const double f = std::abs(q.eval(x));
    const Vec3 g = q.gradient(x);
    const double g_len = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
    if (f == 0) return 0;
    // Local distance |F|/|grad F| back to model units (local = model * inv_scale).
    const double distance = f / (g_len * frame.inv_scale);
    return std::isfinite(distance) ? std::min(distance, kHuge) : kHuge;
  }
  // Bit-identical fields (what a leaf record must share with its node: -0.0 differs from 0.0,
  // a NaN equals the same NaN).
  bool same_bits(const ClippedQuadric& o) const {
    auto doubles = [](const ClippedQuadric& q) {
      std::array<std::uint64_t, 10 + 10 * kMaxSheets> bits{};
      for (int a = 0; a < 3; ++a) {
        bits[a] = std::bit_cast<std::uint64_t>(q.box.lo[a]);
        bits[3 + a] = std::bit_cast<std::uint64_t>(q.box.hi[a]);
        bits[6 + a] = std::bit_cast<std::uint64_t>(q.frame.center[a]);
      }
      bits[9] = std::bit_cast<std::uint64_t>(q.frame.inv_scale);
      for (int s = 0; s < q.sheet_count; ++s)
        for (int i = 0; i < 10; ++i)
          bits[std::size_t(10 + 10 * s + i)] = std::bit_cast<std::uint64_t>(q.sheet(s).c[i]);
      return bits;
    };
    return kind == o.kind && sheet_count == o.sheet_count && outer == o.outer && inner == o.inner &&
           doubles(*this) == doubles(o);
  }
};

// One node of the reconstruction kD-tree. Every node, inner or leaf, keeps its own fit and
// that fit's error, so a coarser model is a cut of the tree, with no refitting.
struct TreeNode {
  ClippedQuadric surface;  // box: the node's cell; kind Empty: no fit (no points, or failed)
  // Max Taubin distance of the node's points to its quadric, in normalized model units
  // (not a fraction of the diagonal); on a leaf, at least the distance by which its surface in
  // the box strays from the points (the two-sided error). 0 for empty nodes.
  double error = 0;
  std::uint32_t point_count = 0;  // points inside the box (not the support)
  // Index of the first child; the second is first_child + 1. 0 means leaf (the root is node 0
  // and nobody's child).
  std::uint32_t first_child = 0;
  std::uint8_t split_axis = 0;
  std::uint8_t depth = 0;
  std::uint16_t reserved = 0;
  double split = 0;  // split plane position along split_axis

  bool is_leaf() const { return first_child == 0; }
  const Box3& box() const { return surface.box; }
  bool has_fit() const { return surface.kind != CellKind::Empty; }
};

// One cell of a cut of the tree (Model::cells): the node's clipped quadric and which node it is.
// What the Embree plugin, the kD-tree tracer and the polygonizer consume.
struct LeafCell {
  ClippedQuadric surface;
  std::uint32_t node = 0;  // index of the tree node this cell was cut from
};

}  // namespace quadrics::core
