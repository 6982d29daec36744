#pragma once
// Which boxes of a tiling share a face: candidates from a grid of buckets (box_grid.hpp), visited
// in the order of a sweep along x over the boxes sorted by their low x.
#include <algorithm>
#include <cstdint>
#include <numeric>
#include <utility>
#include <vector>

#include "quadric_core/box_grid.hpp"
#include "quadric_core/vecmath.hpp"

namespace quadrics::core {

// Calls touch(lo, hi, axis) for every pair of the n boxes (box(i) for i < n) where box lo's hi
// face on `axis` lies on box hi's lo face (bitwise equal planes, as kD splits make them) and the
// two overlap, open, on the other two axes. Pairs come in a fixed order: by the rank in x order
// (low x, then index) of the first box, then of the second, then by axis.
template <class BoxOf, class Touch>
void for_each_face_contact(std::size_t n, BoxOf box, Touch touch) {
  std::vector<std::uint32_t> order(n), rank(n);
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
    return box(a).lo[0] < box(b).lo[0] || (box(a).lo[0] == box(b).lo[0] && a < b);
  });
  for (std::size_t s = 0; s < n; ++s) rank[order[s]] = std::uint32_t(s);
  auto overlap_open = [&](const Box3& p, const Box3& q, int skip) {
    for (int a = 0; a < 3; ++a)
      if (a != skip && !(p.lo[a] < q.hi[a] && q.lo[a] < p.hi[a])) return false;
    return true;
  };
  // Boxes sharing a face meet, closed: the grid's candidates hold every such pair.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs;  // ranks, first < second
  {
    const BoxGrid grid(n, box);
    std::vector<std::uint32_t> seen;
    for (std::size_t i = 0; i < n; ++i)
      grid.for_each_candidate(box(i), seen, std::uint32_t(i + 1), [&](std::uint32_t j) {
        if (rank[j] > rank[i] && box(j).lo[0] <= box(i).hi[0]) pairs.emplace_back(rank[i], rank[j]);
      });
  }
  std::sort(pairs.begin(), pairs.end());
  for (const auto& [s, t] : pairs) {
    const std::uint32_t i = order[s], j = order[t];
    for (int a = 0; a < 3; ++a) {
      if (!overlap_open(box(i), box(j), a)) continue;
      if (box(i).hi[a] == box(j).lo[a]) touch(i, j, a);
      if (box(j).hi[a] == box(i).lo[a]) touch(j, i, a);
    }
  }
}

}  // namespace quadrics::core
