#pragma once
// Which boxes of a tiling share a face: a sweep along x over the boxes sorted by their low x.
#include <algorithm>
#include <cstdint>
#include <numeric>
#include <vector>

#include "quadric_core/vecmath.hpp"

namespace quadrics::core {

// Calls touch(lo, hi, axis) for every pair of the n boxes (box(i) for i < n) where box lo's hi
// face on `axis` lies on box hi's lo face (bitwise equal planes, as kD splits make them) and the
// two overlap, open, on the other two axes. Pairs come in a fixed order.
template <class BoxOf, class Touch>
void for_each_face_contact(std::size_t n, BoxOf box, Touch touch) {
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
    return box(a).lo[0] < box(b).lo[0] || (box(a).lo[0] == box(b).lo[0] && a < b);
  });
  auto overlap_open = [&](const Box3& p, const Box3& q, int skip) {
    for (int a = 0; a < 3; ++a)
      if (a != skip && !(p.lo[a] < q.hi[a] && q.lo[a] < p.hi[a])) return false;
    return true;
  };
  for (std::size_t s = 0; s < n; ++s) {
    const std::uint32_t i = order[s];
    for (std::size_t t = s + 1; t < n && box(order[t]).lo[0] <= box(i).hi[0]; ++t) {
      const std::uint32_t j = order[t];
      for (int a = 0; a < 3; ++a) {
        if (!overlap_open(box(i), box(j), a)) continue;
        if (box(i).hi[a] == box(j).lo[a]) touch(i, j, a);
        if (box(j).hi[a] == box(i).lo[a]) touch(j, i, a);
      }
    }
  }
}

}  // namespace quadrics::core
