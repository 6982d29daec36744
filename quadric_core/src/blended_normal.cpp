#include "quadric_core/blended_normal.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace quadrics::core {
namespace {

// 0 at x <= 0, 1 at x >= 1, C1 in between.
double smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3 - 2 * x);
}

// Cell j's partition weight at p: per axis, how far p is inside the slab (signed, positive
// inside), mapped so that a margin inside is 1, the face 1/2 and a margin outside 0.
double box_weight(const Box3& b, double margin, const Vec3& p) {
  double w = 1;
  for (int a = 0; a < 3; ++a) {
    const double inside = std::min(p[a] - b.lo[a], b.hi[a] - p[a]);
    w *= smoothstep((inside + margin) / (2 * margin));
    if (w == 0) return 0;
  }
  return w;
}

bool grown_boxes_meet(const Box3& a, double ma, const Box3& b, double mb) {
  for (int k = 0; k < 3; ++k)
    if (a.lo[k] - ma > b.hi[k] + mb || b.lo[k] - mb > a.hi[k] + ma) return false;
  return true;
}

}  // namespace

NormalBlender::NormalBlender(std::shared_ptr<const CellSet> cell_set, double margin_fraction)
    : cells_(std::move(cell_set)), margin_(cells_->size()), first_(cells_->size() + 1, 0) {
  const std::size_t n = cells_->size();
  auto box = [&](std::size_t i) -> const Box3& { return (*cells_)[i].surface.box; };
  double max_margin = 0;
  for (std::size_t i = 0; i < n; ++i) {
    margin_[i] = margin_fraction * box(i).smallest_extent();
    max_margin = std::max(max_margin, margin_[i]);
  }
  // Sweep along x: candidates for i start at most 2 * max_margin past its hi.x.
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
    return box(a).lo[0] < box(b).lo[0] || (box(a).lo[0] == box(b).lo[0] && a < b);
  });
  std::vector<std::vector<std::uint32_t>> lists(n);
  for (std::size_t s = 0; s < n; ++s) {
    const std::uint32_t i = order[s];
    const double reach = box(i).hi[0] + margin_[i] + max_margin;
    for (std::size_t t = s + 1; t < n && box(order[t]).lo[0] <= reach; ++t) {
      const std::uint32_t j = order[t];
      if (!grown_boxes_meet(box(i), margin_[i], box(j), margin_[j])) continue;
      lists[i].push_back(j);
      lists[j].push_back(i);
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    std::sort(lists[i].begin(), lists[i].end());  // a fixed summation order: deterministic
    first_[i + 1] = first_[i] + std::uint32_t(lists[i].size());
  }
  ids_.reserve(first_[n]);
  for (const auto& l : lists) ids_.insert(ids_.end(), l.begin(), l.end());
}

std::size_t NormalBlender::memory_bytes() const {
  return margin_.capacity() * sizeof(double) +
         (first_.capacity() + ids_.capacity()) * sizeof(std::uint32_t);
}

std::span<const std::uint32_t> NormalBlender::neighbors(std::uint32_t cell) const {
  return std::span<const std::uint32_t>(ids_).subspan(first_[cell],
                                                      first_[cell + 1] - first_[cell]);
}

Vec3 NormalBlender::normal(std::uint32_t cell, const Vec3& p) const {
  double sum[3] = {0, 0, 0};
  Vec3 own = Vec3::Zero();
  auto add = [&](std::uint32_t j) {
    const ClippedQuadric& c = (*cells_)[j].surface;
    const double w = box_weight(c.box, margin_[j], p);
    if (w == 0 && j != cell) return;
    const Vec3 x = c.frame.to_local(p);
    const Vec3 g = c.quadric.gradient(x);
    const double len = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
    if (!(len > 0)) return;
    if (j == cell) own = {g[0] / len, g[1] / len, g[2] / len};
    // First-order distance from p to cell j's surface, in normalized units.
    const double d = std::abs(c.quadric.eval(x)) / (len * c.frame.inv_scale);
    const double r = d / margin_[j];
    const double k = w / (1 + r * r) / len;
    for (int a = 0; a < 3; ++a) sum[a] += k * g[a];
  };
  // The cell and its neighbours in increasing index order, whichever cell p is on.
  bool own_added = false;
  for (const std::uint32_t j : neighbors(cell)) {
    if (!own_added && j > cell) add(cell), own_added = true;
    add(j);
  }
  if (!own_added) add(cell);
  const double len = std::sqrt(sum[0] * sum[0] + sum[1] * sum[1] + sum[2] * sum[2]);
  if (!(len > 1e-12)) return own;
  const Vec3 n{sum[0] / len, sum[1] / len, sum[2] / len};
  if (n[0] * own[0] + n[1] * own[1] + n[2] * own[2] < 0) return own;  // never face away
  return n;
}

}  // namespace quadrics::core
