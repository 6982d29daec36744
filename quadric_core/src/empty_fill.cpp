#include "quadric_core/empty_fill.hpp"

#include "quadric_core/face_contacts.hpp"

#include <algorithm>
#include <cmath>

namespace quadrics::core {
namespace {

// The sign of each empty leaf's filler (+1 outside, -1 inside). Seeds: a leaf whose fitted
// neighbours agree (their area-weighted vote is at least kDecisiveVote of the area they share
// with it) takes their sign; one on the root box's boundary without such a vote is outside.
// The others take the sign of the nearest seed through empty neighbours (breadth first, seeds
// and neighbours in index order: deterministic). Local votes, not whole regions: a chain of
// empty leaves across the surface layer (cells about the point spacing) would join the inside
// to the outside, and one sign for the joined region is wrong for half of it. A region with no
// seed takes its total vote's sign (outside on a tie).
std::vector<double> empty_signs(std::vector<std::vector<std::uint32_t>>& neighbours,
                                const std::vector<char>& on_boundary,
                                const std::vector<double>& vote,
                                const std::vector<double>& fitted_area) {
  constexpr double kDecisiveVote = 0.5;
  const std::size_t ne = neighbours.size();
  std::vector<double> sign(ne, 0);
  std::vector<std::uint32_t> queue;
  queue.reserve(ne);
  for (std::uint32_t e = 0; e < ne; ++e) {
    std::sort(neighbours[e].begin(), neighbours[e].end());
    if (fitted_area[e] > 0 && std::abs(vote[e]) >= kDecisiveVote * fitted_area[e])
      sign[e] = vote[e] > 0 ? 1.0 : -1.0;
    else if (on_boundary[e])
      sign[e] = 1.0;
    if (sign[e] != 0) queue.push_back(e);
  }
  for (std::size_t head = 0; head < queue.size(); ++head)
    for (const std::uint32_t next : neighbours[queue[head]])
      if (sign[next] == 0) sign[next] = sign[queue[head]], queue.push_back(next);
  // Components without a seed: their vote in total.
  for (std::uint32_t e = 0; e < ne; ++e) {
    if (sign[e] != 0) continue;
    std::vector<std::uint32_t> component{e};
    double total = 0;
    sign[e] = 2;  // visited
    for (std::size_t head = 0; head < component.size(); ++head) {
      total += vote[component[head]];
      for (const std::uint32_t next : neighbours[component[head]])
        if (sign[next] == 0) sign[next] = 2, component.push_back(next);
    }
    for (const std::uint32_t c : component) sign[c] = total >= 0 ? 1.0 : -1.0;
  }
  return sign;
}

// The rectangle two face-sharing boxes share on the plane x_axis = plane: its centre and area.
double shared_face(const Box3& p, const Box3& q, int axis, double plane, Vec3& centre) {
  double area = 1;
  for (int a = 0; a < 3; ++a) {
    if (a == axis) {
      centre[a] = plane;
      continue;
    }
    const double lo = std::max(p.lo[a], q.lo[a]), hi = std::min(p.hi[a], q.hi[a]);
    centre[a] = 0.5 * (lo + hi);
    area *= hi - lo;
  }
  return area;
}

}  // namespace

std::vector<LeafCell> filler_cells(std::span<const LeafCell> fitted,
                                   std::span<const std::pair<std::uint32_t, Box3>> empty,
                                   const Box3& root) {
  const std::size_t nf = fitted.size(), ne = empty.size(), n = nf + ne;
  auto box = [&](std::size_t i) -> const Box3& {
    return i < nf ? fitted[i].surface.box : empty[i - nf].second;
  };
  // Each empty leaf's contacts: its empty neighbours, and the area-weighted vote of its fitted
  // neighbours' signs at their shared faces' centres.
  std::vector<std::vector<std::uint32_t>> empty_neighbours(ne);
  std::vector<char> on_boundary(ne, 0);
  std::vector<double> vote(ne, 0), fitted_area(ne, 0);
  for (std::size_t e = 0; e < ne; ++e)
    for (int a = 0; a < 3; ++a)
      if (box(nf + e).lo[a] <= root.lo[a] || box(nf + e).hi[a] >= root.hi[a]) on_boundary[e] = 1;
  for_each_face_contact(n, box, [&](std::uint32_t lo, std::uint32_t hi, int a) {
    if (lo < nf && hi < nf) return;
    Vec3 centre;
    const double area = shared_face(box(lo), box(hi), a, box(lo).hi[a], centre);
    if (lo >= nf && hi >= nf) {
      empty_neighbours[lo - nf].push_back(std::uint32_t(hi - nf));
      empty_neighbours[hi - nf].push_back(std::uint32_t(lo - nf));
    } else {
      const std::size_t f = lo < nf ? lo : hi, e = (lo < nf ? hi : lo) - nf;
      const double g = fitted[f].surface.eval(centre);
      vote[e] += g > 0 ? area : g < 0 ? -area : 0;
      fitted_area[e] += area;
    }
  });
  const std::vector<double> sign = empty_signs(empty_neighbours, on_boundary, vote, fitted_area);
  std::vector<LeafCell> fillers(ne);
  for (std::size_t e = 0; e < ne; ++e) {
    LeafCell& c = fillers[e];
    c.node = empty[e].first;
    c.surface.box = empty[e].second;
    c.surface.kind = CellKind::Filler;
    c.surface.frame.center = c.surface.box.center();
    c.surface.frame.inv_scale = 1 / c.surface.box.diagonal();
    // G = F / inv_scale = sign * kFillerFraction * smallest extent.
    c.surface.quadric.c[9] =
        sign[e] * kFillerFraction * c.surface.box.smallest_extent() * c.surface.frame.inv_scale;
  }
  return fillers;
}

}  // namespace quadrics::core
