#include "quadric_core/empty_fill.hpp"

#include "quadric_core/face_contacts.hpp"

#include <algorithm>
#include <numeric>

namespace quadrics::core {
namespace {

// Union-find over the empty leaves.
struct Regions {
  std::vector<std::uint32_t> parent;
  explicit Regions(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
  std::uint32_t find(std::uint32_t i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  }
  void join(std::uint32_t a, std::uint32_t b) {
    a = find(a), b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);  // the lower index leads: deterministic
  }
};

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
  Regions regions(ne);
  std::vector<char> on_boundary(ne, 0);
  std::vector<double> vote(ne, 0);
  for (std::size_t e = 0; e < ne; ++e)
    for (int a = 0; a < 3; ++a)
      if (box(nf + e).lo[a] <= root.lo[a] || box(nf + e).hi[a] >= root.hi[a]) on_boundary[e] = 1;
  for_each_face_contact(n, box, [&](std::uint32_t lo, std::uint32_t hi, int a) {
    if (lo < nf && hi < nf) return;
    Vec3 centre;
    const double area = shared_face(box(lo), box(hi), a, box(lo).hi[a], centre);
    if (lo >= nf && hi >= nf) {
      regions.join(std::uint32_t(lo - nf), std::uint32_t(hi - nf));
    } else {
      const std::size_t f = lo < nf ? lo : hi, e = (lo < nf ? hi : lo) - nf;
      const double g = fitted[f].surface.eval(centre);
      vote[e] += g > 0 ? area : g < 0 ? -area : 0;
    }
  });
  std::vector<char> region_outside(ne, 0);
  std::vector<double> region_vote(ne, 0);
  for (std::size_t e = 0; e < ne; ++e) {
    const std::uint32_t r = regions.find(std::uint32_t(e));
    region_outside[r] |= on_boundary[e];
    region_vote[r] += vote[e];
  }
  std::vector<LeafCell> fillers(ne);
  for (std::size_t e = 0; e < ne; ++e) {
    const std::uint32_t r = regions.find(std::uint32_t(e));
    const double sign = region_outside[r] || region_vote[r] >= 0 ? 1.0 : -1.0;
    LeafCell& c = fillers[e];
    c.node = empty[e].first;
    c.surface.box = empty[e].second;
    c.surface.kind = CellKind::Filler;
    c.surface.frame.center = c.surface.box.center();
    c.surface.frame.inv_scale = 1 / c.surface.box.diagonal();
    // G = F / inv_scale = sign * kFillerFraction * smallest extent.
    c.surface.quadric.c[9] =
        sign * kFillerFraction * c.surface.box.smallest_extent() * c.surface.frame.inv_scale;
  }
  return fillers;
}

}  // namespace quadrics::core
