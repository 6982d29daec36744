#include "reconstruct/zero_set.hpp"

#include <cmath>

#include "quadric_core/quadratic.hpp"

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

// Roots of a0 + a1 s + a2 s^2 in [0, 1], ascending, a double root once.
int roots_in_unit(double a0, double a1, double a2, double out[2]) {
  double x[2];
  const int found = core::quadratic_roots(a0, a1, a2, x);
  int n = 0;
  for (int k = 0; k < found; ++k)
    if (x[k] >= 0 && x[k] <= 1 && (n == 0 || x[k] != out[n - 1])) out[n++] = x[k];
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
