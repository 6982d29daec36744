// The bucket grid (box_grid.hpp) and the face contacts built on it (face_contacts.hpp): every
// box meeting a query is a candidate, each once; the contacts of a random kD tiling are those
// of the brute-force sweep, in its order.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <tuple>
#include <vector>

#include "quadric_core/box_grid.hpp"
#include "quadric_core/face_contacts.hpp"

namespace quadrics::core {
namespace {

bool meet_closed(const Box3& p, const Box3& q) {
  for (int a = 0; a < 3; ++a)
    if (!(p.lo[a] <= q.hi[a] && q.lo[a] <= p.hi[a])) return false;
  return true;
}

// A kD tiling of the unit cube: random splits, down to a random depth (cells of very different
// sizes side by side, as reconstruction makes).
void split(const Box3& b, int depth, std::mt19937_64& rng, std::vector<Box3>& out) {
  std::uniform_real_distribution<double> u(0, 1);
  if (depth == 0 || (depth <= 6 && u(rng) < 0.3)) {
    out.push_back(b);
    return;
  }
  int axis = 0;
  for (int a = 1; a < 3; ++a)
    if (b.extent(a) > b.extent(axis)) axis = a;
  const double mid = 0.5 * (b.lo[axis] + b.hi[axis]);
  Box3 lo = b, hi = b;
  lo.hi[axis] = mid, hi.lo[axis] = mid;
  split(lo, depth - 1, rng, out);
  split(hi, depth - 1, rng, out);
}

std::vector<Box3> tiling(unsigned seed, int depth) {
  std::mt19937_64 rng(seed);
  std::vector<Box3> boxes;
  split(Box3{{0, 0, 0}, {1, 1, 1}}, depth, rng, boxes);
  return boxes;
}

TEST(BoxGrid, EveryBoxMeetingTheQueryIsACandidateOnce) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-0.2, 1.2), size(0, 0.3);
  std::vector<Box3> boxes(3000);
  for (Box3& b : boxes)
    for (int a = 0; a < 3; ++a) {
      b.lo[a] = u(rng);
      b.hi[a] = b.lo[a] + (a == 0 ? size(rng) : 0.1 * size(rng));
    }
  const BoxGrid grid(boxes.size(), [&](std::size_t i) -> const Box3& { return boxes[i]; });
  std::vector<std::uint32_t> seen;
  for (std::uint32_t q = 0; q < 300; ++q) {
    Box3 query;
    for (int a = 0; a < 3; ++a) query.lo[a] = u(rng) - 0.3, query.hi[a] = query.lo[a] + size(rng);
    std::vector<std::uint32_t> found;
    grid.for_each_candidate(query, seen, q + 1, [&](std::uint32_t i) { found.push_back(i); });
    std::vector<std::uint32_t> unique = found;
    std::sort(unique.begin(), unique.end());
    EXPECT_EQ(std::unique(unique.begin(), unique.end()), unique.end()) << "query " << q;
    std::size_t meeting = 0;
    for (std::uint32_t i = 0; i < boxes.size(); ++i)
      if (meet_closed(boxes[i], query)) {
        ++meeting;
        EXPECT_TRUE(std::binary_search(unique.begin(), unique.end(), i)) << q << " " << i;
      }
    // Candidates are few beyond those that meet: the grid prunes.
    EXPECT_LT(found.size(), meeting + 200) << q;
  }
}

TEST(BoxGrid, FaceContactsMatchTheSweepInItsOrder) {
  for (const unsigned seed : {1u, 2u, 3u}) {
    const std::vector<Box3> boxes = tiling(seed, 14);
    ASSERT_GT(boxes.size(), 1000u);
    auto box = [&](std::size_t i) -> const Box3& { return boxes[i]; };
    using Contact = std::tuple<std::uint32_t, std::uint32_t, int>;
    std::vector<Contact> grid_contacts, sweep;
    for_each_face_contact(boxes.size(), box, [&](std::uint32_t lo, std::uint32_t hi, int a) {
      grid_contacts.emplace_back(lo, hi, a);
    });
    // The sweep the grid replaced: every later box in x order up to this one's high x.
    std::vector<std::uint32_t> order(boxes.size());
    for (std::uint32_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
      return box(a).lo[0] < box(b).lo[0] || (box(a).lo[0] == box(b).lo[0] && a < b);
    });
    auto overlap_open = [&](const Box3& p, const Box3& q, int skip) {
      for (int a = 0; a < 3; ++a)
        if (a != skip && !(p.lo[a] < q.hi[a] && q.lo[a] < p.hi[a])) return false;
      return true;
    };
    for (std::size_t s = 0; s < order.size(); ++s)
      for (std::size_t t = s + 1; t < order.size() && box(order[t]).lo[0] <= box(order[s]).hi[0];
           ++t) {
        const std::uint32_t i = order[s], j = order[t];
        for (int a = 0; a < 3; ++a) {
          if (!overlap_open(box(i), box(j), a)) continue;
          if (box(i).hi[a] == box(j).lo[a]) sweep.emplace_back(i, j, a);
          if (box(j).hi[a] == box(i).lo[a]) sweep.emplace_back(j, i, a);
        }
      }
    EXPECT_GT(sweep.size(), 2 * boxes.size());
    EXPECT_EQ(grid_contacts, sweep) << "seed " << seed;
  }
}

}  // namespace
}  // namespace quadrics::core
