#pragma once
// Which of many boxes may meet a query box: a uniform grid of buckets over their bounds, each
// box listed in every bucket its closed extent reaches. The cells of a fine model number in the
// hundreds of thousands; a sweep along one axis compared each with every box of its slab
// (minutes for 174k cells), the grid with the few that share its buckets.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "quadric_core/vecmath.hpp"

namespace quadrics::core {

class BoxGrid {
 public:
  // The n boxes box(i), buckets over their union: about sqrt(n / 16) per axis (the cells of a
  // model crowd along its surface, a 2D set), at most kMaxPerAxis.
  template <class BoxOf>
  BoxGrid(std::size_t n, BoxOf box) : n_(n) {
    for (std::size_t i = 0; i < n; ++i) bounds_.extend(box(i));
    const double per_axis = std::sqrt(double(n) / 16.0);
    cells_ = int(std::clamp(per_axis, 1.0, double(kMaxPerAxis)));
    for (int a = 0; a < 3; ++a) {
      const double extent = bounds_.hi[a] - bounds_.lo[a];
      inv_step_[a] = extent > 0 ? double(cells_) / extent : 0.0;
    }
    // Counting pass, then filling: one array of ids, bucket b's at first_[b] .. first_[b + 1].
    first_.assign(std::size_t(cells_) * cells_ * cells_ + 1, 0);
    for (std::size_t i = 0; i < n; ++i)
      for_each_bucket(box(i), [&](std::size_t b) { ++first_[b + 1]; });
    for (std::size_t b = 1; b < first_.size(); ++b) first_[b] += first_[b - 1];
    ids_.resize(first_.back());
    std::vector<std::size_t> next(first_.begin(), first_.end() - 1);
    for (std::size_t i = 0; i < n; ++i)
      for_each_bucket(box(i), [&](std::size_t b) { ids_[next[b]++] = std::uint32_t(i); });
  }

  // Calls fn(i) once for each box sharing a bucket with `query` (a superset of those whose
  // closed extent meets it), in no particular order. `seen` is the caller's scratch of n
  // entries, zero before the first call; `tag` must differ from every earlier call's and be
  // non-zero.
  template <class Fn>
  void for_each_candidate(const Box3& query, std::vector<std::uint32_t>& seen, std::uint32_t tag,
                          Fn fn) const {
    seen.resize(n_, 0);
    for_each_bucket(query, [&](std::size_t b) {
      for (std::size_t k = first_[b]; k < first_[b + 1]; ++k) {
        const std::uint32_t i = ids_[k];
        if (seen[i] == tag) continue;
        seen[i] = tag;
        fn(i);
      }
    });
  }

 private:
  static constexpr int kMaxPerAxis = 128;

  int bucket_of(double x, int a) const {
    const double u = (x - bounds_.lo[a]) * inv_step_[a];
    if (!(u > 0)) return 0;  // also NaN
    return std::min(int(u), cells_ - 1);
  }
  template <class Fn>
  void for_each_bucket(const Box3& b, Fn fn) const {
    int lo[3], hi[3];
    for (int a = 0; a < 3; ++a) lo[a] = bucket_of(b.lo[a], a), hi[a] = bucket_of(b.hi[a], a);
    for (int z = lo[2]; z <= hi[2]; ++z)
      for (int y = lo[1]; y <= hi[1]; ++y)
        for (int x = lo[0]; x <= hi[0]; ++x)
          fn((std::size_t(z) * std::size_t(cells_) + std::size_t(y)) * std::size_t(cells_) +
             std::size_t(x));
  }

  std::size_t n_;
  Box3 bounds_;
  int cells_ = 1;
  double inv_step_[3] = {0, 0, 0};
  std::vector<std::size_t> first_;
  std::vector<std::uint32_t> ids_;
};

}  // namespace quadrics::core
