#include "quadric_core/kdtree_tracer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include "quadric_core/intersect.hpp"
#include "util/error.hpp"

namespace quadrics::core {
namespace {

constexpr int kMaxDepth = 255;  // TreeNode::depth is 8 bits: deeper trees are malformed

// Relative slack on t intervals: node intervals only order the traversal and end it early, so
// erring on the wide side costs a little time and never a hit (the kernel gets the full
// [tnear, best t] range and clips to the cell itself).
constexpr double kSlack = 1e-9;

Error malformed(const std::string& what) {
  return Error("kdtree tracer", "malformed model tree: " + what);
}

}  // namespace

KdTreeTracer::KdTreeTracer(const Model& model, std::optional<double> error_level)
    : KdTreeTracer(model, model.nodes.empty() ? nullptr : CellSet::cut(model, error_level)) {}

KdTreeTracer::KdTreeTracer(const Model& model, std::shared_ptr<const CellSet> cells)
    : cells_(std::move(cells)) {
  if (model.nodes.empty()) throw malformed("no nodes");
  if (!cells_) throw malformed("no cells");
  if (!(cells_->transform() == model.transform))
    throw malformed("the cells are not the model's (their transforms differ)");
  root_box_ = model.root_box();

  const std::size_t count = model.nodes.size();
  nodes_.assign(count, Node{0, 0, kNothing});
  for (std::uint32_t c = 0; c < cells_->size(); ++c) {
    const LeafCell& cell = (*cells_)[c];
    const std::uint32_t n = cell.node;
    if (n >= count)
      throw malformed("cell " + std::to_string(c) + " names node " + std::to_string(n));
    if (nodes_[n].kind == kCell) throw malformed("two cells name node " + std::to_string(n));
    const bool filler_ok = cell.surface.kind == CellKind::Filler && !model.nodes[n].has_fit() &&
                           model.nodes[n].is_leaf() && cell.surface.box == model.nodes[n].box();
    if (!filler_ok && !cell.surface.same_bits(model.nodes[n].surface))
      throw malformed("cell " + std::to_string(c) + " differs from its node " + std::to_string(n));
    nodes_[n] = Node{0, c, kCell};
  }
  // Inner nodes above the cut; checked top-down so cycles and deep chains are caught.
  std::vector<std::pair<std::uint32_t, int>> todo{{0, 0}};
  while (!todo.empty()) {
    const auto [i, depth] = todo.back();
    todo.pop_back();
    const TreeNode& n = model.nodes[i];
    if (nodes_[i].kind == kCell || n.is_leaf()) continue;
    if (depth >= kMaxDepth) throw malformed("deeper than " + std::to_string(kMaxDepth));
    if (n.first_child <= i || std::size_t(n.first_child) + 1 >= count)
      throw malformed("node " + std::to_string(i) + " has child index " +
                      std::to_string(n.first_child));
    if (n.split_axis > 2) throw malformed("node " + std::to_string(i) + " splits axis > 2");
    nodes_[i] = Node{n.split, n.first_child, n.split_axis};
    todo.push_back({n.first_child, depth + 1});
    todo.push_back({n.first_child + 1, depth + 1});
  }
}

std::optional<TracerHit> KdTreeTracer::intersect(const Ray& ray, double tnear, double tfar) const {
  return trace<false>(ray, tnear, tfar);
}

bool KdTreeTracer::occluded(const Ray& ray, double tnear, double tfar) const {
  return trace<true>(ray, tnear, tfar).has_value();
}

template <bool kAnyHit>
std::optional<TracerHit> KdTreeTracer::trace(const Ray& input_ray, double tnear,
                                             double tfar) const {
  // Same map as the Embree callbacks, so both feed the kernel identical rays.
  const Ray ray = cells_->transform().to_normalized(input_ray);
  // Clip to the root box, a hair enlarged (the kernel accepts hits on the faces).
  double t0 = tnear, t1 = tfar;
  const double pad = 1e-6 * root_box_.diagonal();
  for (int a = 0; a < 3; ++a) {
    const double lo = root_box_.lo[a] - pad, hi = root_box_.hi[a] + pad;
    const double o = ray.origin[a], d = ray.direction[a];
    if (d == 0) {
      if (o < lo || o > hi) return std::nullopt;
      continue;
    }
    double ta = (lo - o) / d, tb = (hi - o) / d;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  if (!(t0 <= t1)) return std::nullopt;

  struct Entry {
    std::uint32_t node;
    double tmin, tmax;
  };
  Entry stack[kMaxDepth + 1];
  int size = 0;
  stack[size++] = {0, t0, t1};

  std::optional<QuadricHit> best;
  std::uint32_t best_cell = 0;
  double best_t = tfar;
  while (size > 0) {
    Entry e = stack[--size];
    if (e.tmin > best_t + kSlack * (std::abs(best_t) + 1)) continue;
    for (;;) {
      const Node& n = nodes_[e.node];
      if (n.kind == kNothing) break;
      if (n.kind == kCell) {
        const auto hit = cells_->intersect(n.index, ray, tnear, best_t);
        if (hit) {
          best = hit;
          best_cell = n.index;
          best_t = hit->t;
          if constexpr (kAnyHit) size = 0;
        }
        break;
      }
      const double o = ray.origin[n.kind], d = ray.direction[n.kind];
      const std::uint32_t below = n.index, above = n.index + 1;
      if (d == 0) {  // parallel to the plane: the origin's side (both when on the plane)
        if (o < n.split)
          e.node = below;
        else if (o > n.split)
          e.node = above;
        else {
          stack[size++] = {above, e.tmin, e.tmax};
          e.node = below;
        }
        continue;
      }
      // `near` holds the ray for t below the plane crossing ts.
      const std::uint32_t near = d > 0 ? below : above, far = d > 0 ? above : below;
      const double ts = (n.split - o) / d;
      const double slack = kSlack * (std::abs(ts) + std::abs(e.tmax - e.tmin) + 1);
      if (ts > e.tmax + slack) {
        e.node = near;
      } else if (ts < e.tmin - slack) {
        e.node = far;
      } else {
        const double mid = std::clamp(ts, e.tmin, e.tmax);
        stack[size++] = {far, mid, e.tmax};
        e = {near, e.tmin, mid};
      }
    }
  }
  if (!best) return std::nullopt;

  TracerHit out;
  out.t = best->t;
  out.cell = best_cell;
  const Vec3& g = best->gradient;
  const double len = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
  const double inv = len > 0 ? 1.0 / len : 0.0;
  out.normal = {g[0] * inv, g[1] * inv, g[2] * inv};
  out.u = best->u;
  out.v = best->v;
  return out;
}

}  // namespace quadrics::core
