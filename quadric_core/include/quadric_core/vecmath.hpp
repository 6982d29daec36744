#pragma once
// The project's one vector and box vocabulary, shared by every library: points, directions and
// normals are Vec3 (Eigen's 3-vector of doubles: header-only, unaligned, 24 bytes, the same
// layout as double[3]), boxes are Box3, rays are Ray. Coefficient-wise Eigen operations round
// exactly like the scalar expressions they stand for, so code that needs bit-identical results
// across lanes (the ray kernel) may use either form.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>

namespace quadrics {

using Vec3 = Eigen::Vector3d;

// Axis-aligned box. Default-constructed it is empty (lo = +inf, hi = -inf), so extend() builds
// the bounds of anything.
struct Box3 {
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 hi = Vec3::Constant(-std::numeric_limits<double>::infinity());

  Box3() = default;
  Box3(const Vec3& lo_, const Vec3& hi_) : lo(lo_), hi(hi_) {}

  bool is_empty() const { return !(lo[0] <= hi[0] && lo[1] <= hi[1] && lo[2] <= hi[2]); }
  double extent(int axis) const { return hi[axis] - lo[axis]; }
  double largest_extent() const { return std::max(std::max(extent(0), extent(1)), extent(2)); }
  double smallest_extent() const { return std::min(std::min(extent(0), extent(1)), extent(2)); }
  double center(int axis) const { return 0.5 * (lo[axis] + hi[axis]); }
  Vec3 center() const { return {center(0), center(1), center(2)}; }
  // hi - lo, per axis.
  Vec3 size() const { return hi - lo; }
  // Length of the main diagonal.
  double diagonal() const {
    return std::sqrt(extent(0) * extent(0) + extent(1) * extent(1) + extent(2) * extent(2));
  }
  int longest_axis() const {
    int a = 0;
    for (int i = 1; i < 3; ++i)
      if (extent(i) > extent(a)) a = i;
    return a;
  }
  // Corner i: bit a of i picks hi (1) or lo (0) on axis a.
  Vec3 corner(int i) const {
    return {(i & 1) ? hi[0] : lo[0], (i & 2) ? hi[1] : lo[1], (i & 4) ? hi[2] : lo[2]};
  }
  bool contains(const Vec3& p) const {
    for (int i = 0; i < 3; ++i)
      if (p[i] < lo[i] || p[i] > hi[i]) return false;
    return true;
  }
  bool contains(const Box3& b) const {
    for (int i = 0; i < 3; ++i)
      if (b.lo[i] < lo[i] || b.hi[i] > hi[i]) return false;
    return true;
  }
  void extend(const Vec3& p) {
    for (int i = 0; i < 3; ++i) lo[i] = std::min(lo[i], p[i]), hi[i] = std::max(hi[i], p[i]);
  }
  void extend(const Box3& b) {
    if (!b.is_empty()) extend(b.lo), extend(b.hi);
  }
  // Grown by `pad` on every side.
  Box3 grown(double pad) const { return {lo - Vec3::Constant(pad), hi + Vec3::Constant(pad)}; }
  bool operator==(const Box3& b) const { return lo == b.lo && hi == b.hi; }
};

struct Ray {
  Vec3 origin = Vec3::Zero();
  Vec3 direction = Vec3::UnitZ();  // need not be unit length
};

}  // namespace quadrics
