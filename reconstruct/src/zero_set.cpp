#include "reconstruct/zero_set.hpp"

#include <cmath>

namespace quadrics::reconstruction {
namespace {

// A root of one sheet is on a feature cell's zero set when F there is this close to 0 (local
// units, O(1) in the cell): the sheet is the active one, up to rounding.
constexpr double kOnSurface = 1e-9;

// F along p(s) = origin + s * step (s in [0, 1]) as a0 + a1 s + a2 s^2, in local units.
void line_quadratic(const core::ClippedQuadric& cell, int sheet, const Vec3& origin,
                    const Vec3& step, double& a0, double& a1, double& a2) {
  const core::Quadric& q = cell.sheet(sheet);
  const Vec3 x = cell.frame.to_local(origin);
  const double s = cell.frame.inv_scale;
  const Vec3 u{step[0] * s, step[1] * s, step[2] * s};
  const auto& c = q.c;
  const Vec3 g = q.gradient(x);
  a0 = q.eval(x);
  a1 = g[0] * u[0] + g[1] * u[1] + g[2] * u[2];
  a2 = u[0] * (c[0] * u[0] + 2 * (c[1] * u[1] + c[2] * u[2])) +
       u[1] * (c[4] * u[1] + 2 * c[5] * u[2]) + u[2] * c[7] * u[2];
}

// Roots of a0 + a1 s + a2 s^2 in [0, 1], ascending (numerically stable form).
int roots_in_unit(double a0, double a1, double a2, double out[2]) {
  int n = 0;
  auto keep = [&](double s) {
    if (s >= 0 && s <= 1) out[n++] = s;
  };
  const double scale = std::abs(a0) + std::abs(a1) + std::abs(a2);
  if (!(scale > 0)) return 0;
  if (std::abs(a2) <= 1e-12 * scale) {
    if (a1 != 0) keep(-a0 / a1);
    return n;
  }
  const double disc = a1 * a1 - 4 * a2 * a0;
  if (disc < 0) return 0;
  const double qv = -0.5 * (a1 + std::copysign(std::sqrt(disc), a1));
  double r0 = qv / a2, r1 = qv != 0 ? a0 / qv : r0;
  if (r0 > r1) std::swap(r0, r1);
  keep(r0);
  if (r1 != r0) keep(r1);
  return n;
}

}  // namespace

void sample_zero_set(const core::ClippedQuadric& q, const Box3& box, int lines,
                     std::vector<Vec3>& out) {
  for (int a = 0; a < 3; ++a) {
    const int b = (a + 1) % 3, c = (a + 2) % 3;
    Vec3 step{0, 0, 0};
    step[a] = box.hi[a] - box.lo[a];
    for (int i = 0; i < lines; ++i)
      for (int j = 0; j < lines; ++j) {
        Vec3 origin;
        origin[a] = box.lo[a];
        origin[b] = box.lo[b] + (i + 0.5) / lines * (box.hi[b] - box.lo[b]);
        origin[c] = box.lo[c] + (j + 0.5) / lines * (box.hi[c] - box.lo[c]);
        // A feature cell's zero set: the roots of each sheet where that sheet is F.
        for (int sheet = 0; sheet < q.sheet_count; ++sheet) {
          double a0, a1, a2, s[2];
          line_quadratic(q, sheet, origin, step, a0, a1, a2);
          const int n = roots_in_unit(a0, a1, a2, s);
          for (int k = 0; k < n; ++k) {
            Vec3 p = origin;
            p[a] += s[k] * step[a];
            if (q.has_sheets() && !(std::abs(q.eval(p)) <= kOnSurface)) continue;
            out.push_back(p);
          }
        }
      }
  }
}

}  // namespace quadrics::reconstruction
