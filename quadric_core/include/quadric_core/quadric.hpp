#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include "quadric_core/vecmath.hpp"

namespace quadrics::core {

// F(x,y,z) = a x^2 + 2b xy + 2c xz + 2d x + e y^2 + 2f yz + 2g y + h z^2 + 2i z + j
// with coefficients c = {a, b, c, d, e, f, g, h, i, j}: the symmetric 4x4 matrix
//   | a b c d |
//   | b e f g |
//   | c f h i |
//   | d g i j |
// (x, y, z) are *local* coordinates of a LocalFrame, never model coordinates: keeping
// coefficients in a frame centered on the cell and scaled to it keeps them O(1) in tiny
// cells (the thesis's precision problem).
struct Quadric {
  std::array<double, 10> c{};

  double eval(double x, double y, double z) const {
    return x * (c[0] * x + 2 * (c[1] * y + c[2] * z + c[3])) +
           y * (c[4] * y + 2 * (c[5] * z + c[6])) + z * (c[7] * z + 2 * c[8]) + c[9];
  }
  double eval(const Vec3& x) const { return eval(x[0], x[1], x[2]); }
  // Gradient of F with respect to the local coordinates.
  Vec3 gradient(double x, double y, double z) const {
    return {2 * (c[0] * x + c[1] * y + c[2] * z + c[3]),
            2 * (c[1] * x + c[4] * y + c[5] * z + c[6]),
            2 * (c[2] * x + c[5] * y + c[7] * z + c[8])};
  }
  Vec3 gradient(const Vec3& x) const { return gradient(x[0], x[1], x[2]); }
  bool operator==(const Quadric&) const = default;
};

// Local frame: local = (model - center) * inv_scale.
struct LocalFrame {
  Vec3 center = Vec3::Zero();
  double inv_scale = 1.0;

  Vec3 to_local(const Vec3& p) const {
    return {(p[0] - center[0]) * inv_scale, (p[1] - center[1]) * inv_scale,
            (p[2] - center[2]) * inv_scale};
  }
  bool operator==(const LocalFrame& f) const {
    return center == f.center && inv_scale == f.inv_scale;
  }
};

// What a cell's function is. Bivariate quadrics are stored expanded into the same general
// 10-coefficient form (a height field composed with the frame's rotation is a quadric), so one
// intersection routine serves both; the kind is kept for statistics and the `kind` AOV. Filler
// cells are never stored: a blended CellSet makes them from the cut's empty leaves
// (empty_fill.hpp). Edge and corner cells hold two, or three or more, sheets combined by max
// and min (sharp features, ClippedQuadric::sheet_count).
enum class CellKind : std::uint32_t {
  Empty = 0,
  Bivariate = 1,
  General = 2,
  Filler = 3,
  Edge = 4,
  Corner = 5
};

inline const char* to_string(CellKind k) {
  switch (k) {
    case CellKind::Empty:
      return "empty";
    case CellKind::Bivariate:
      return "bivariate";
    case CellKind::General:
      return "general";
    case CellKind::Filler:
      return "filler";
    case CellKind::Edge:
      return "edge";
    case CellKind::Corner:
      return "corner";
  }
  return "unknown";
}

}  // namespace quadrics::core
