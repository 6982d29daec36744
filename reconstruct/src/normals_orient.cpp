// Consistent orientation: Hoppe's minimum spanning forest, a sensor position, and the
// disagreement count that tells how well either worked.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <numeric>

#include "reconstruct/normals.hpp"

namespace quadrics::reconstruction {
namespace {

constexpr std::size_t kGrain = 4096;

struct Edge {
  float weight;
  std::uint32_t a, b;  // a < b

  bool operator<(const Edge& o) const {
    if (weight != o.weight) return weight < o.weight;
    if (a != o.a) return a < o.a;
    return b < o.b;
  }
};

double dot_normals(const io::PointCloud& c, std::size_t i, std::size_t j) {
  return double(c.nx[i]) * c.nx[j] + double(c.ny[i]) * c.ny[j] + double(c.nz[i]) * c.nz[j];
}

void flip(io::PointCloud& c, std::size_t i) {
  c.nx[i] = -c.nx[i], c.ny[i] = -c.ny[i], c.nz[i] = -c.nz[i];
}

bool lists(const NeighbourGraph& graph, std::uint32_t i, std::uint32_t j) {
  const std::uint32_t* row = graph.of(i);
  return std::find(row, row + graph.k, j) != row + graph.k;
}

// Each undirected edge once: i emits (i, j) for its neighbour j unless j lists i and has the
// smaller index (then j emits it).
bool emits(const NeighbourGraph& graph, std::uint32_t i, std::uint32_t j) {
  return j != i && (i < j || !lists(graph, j, i));
}

// The symmetrised k-NN graph's edges weighted by 1 - |n_i . n_j|, sorted (weight, a, b):
// a total order, so the forest does not depend on thread count.
std::vector<Edge> weighted_edges(const io::PointCloud& cloud, const NeighbourGraph& graph) {
  const std::size_t n = graph.size();
  std::vector<std::size_t> offset(n + 1, 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kGrain), [&](const auto& r) {
    for (std::size_t i = r.begin(); i < r.end(); ++i) {
      const std::uint32_t* row = graph.of(i);
      std::size_t count = 0;
      for (std::size_t m = 0; m < graph.k; ++m) count += emits(graph, std::uint32_t(i), row[m]);
      offset[i + 1] = count;
    }
  });
  std::partial_sum(offset.begin(), offset.end(), offset.begin());
  std::vector<Edge> edges(offset[n]);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kGrain), [&](const auto& r) {
    for (std::size_t i = r.begin(); i < r.end(); ++i) {
      const std::uint32_t* row = graph.of(i);
      std::size_t out = offset[i];
      for (std::size_t m = 0; m < graph.k; ++m) {
        const std::uint32_t j = row[m];
        if (!emits(graph, std::uint32_t(i), j)) continue;
        const float w = static_cast<float>(1.0 - std::abs(dot_normals(cloud, i, j)));
        edges[out++] = {std::max(w, 0.0f), std::min<std::uint32_t>(i, j),
                        std::max<std::uint32_t>(i, j)};
      }
    }
  });
  tbb::parallel_sort(edges.begin(), edges.end());
  return edges;
}

class DisjointSets {
 public:
  explicit DisjointSets(std::size_t n) : parent_(n) {
    std::iota(parent_.begin(), parent_.end(), 0u);
  }
  std::uint32_t find(std::uint32_t v) {
    while (parent_[v] != v) v = parent_[v] = parent_[parent_[v]];  // path halving
    return v;
  }
  bool unite(std::uint32_t a, std::uint32_t b) {
    a = find(a), b = find(b);
    if (a == b) return false;
    if (a > b) std::swap(a, b);
    parent_[b] = a;  // smaller root wins: no rank array, still shallow after halving
    return true;
  }

 private:
  std::vector<std::uint32_t> parent_;
};

// Kruskal's forest as adjacency lists (CSR).
struct Forest {
  std::vector<std::uint32_t> offset, adjacent;
};

Forest spanning_forest(std::size_t n, const std::vector<Edge>& edges) {
  DisjointSets sets(n);
  std::vector<Edge> kept;
  kept.reserve(n);
  for (const Edge& e : edges)
    if (sets.unite(e.a, e.b)) kept.push_back(e);
  Forest forest;
  forest.offset.assign(n + 1, 0);
  for (const Edge& e : kept) ++forest.offset[e.a + 1], ++forest.offset[e.b + 1];
  std::partial_sum(forest.offset.begin(), forest.offset.end(), forest.offset.begin());
  forest.adjacent.resize(2 * kept.size());
  std::vector<std::uint32_t> fill(forest.offset.begin(), forest.offset.end() - 1);
  for (const Edge& e : kept) forest.adjacent[fill[e.a]++] = e.b, forest.adjacent[fill[e.b]++] = e.a;
  return forest;
}

// Tree roots: per connected part, the highest point (largest z, then smallest index).
std::vector<std::uint32_t> seeds(const io::PointCloud& cloud, const Forest& forest) {
  const std::size_t n = cloud.size();
  std::vector<std::uint32_t> part(n, UINT32_MAX), seed_of_part;
  std::vector<std::uint32_t> stack;
  for (std::uint32_t s = 0; s < n; ++s) {
    if (part[s] != UINT32_MAX) continue;
    const auto id = static_cast<std::uint32_t>(seed_of_part.size());
    std::uint32_t best = s;
    part[s] = id;
    stack.push_back(s);
    while (!stack.empty()) {
      const std::uint32_t v = stack.back();
      stack.pop_back();
      // A total order (z, then -index), so the visiting order does not matter.
      if (cloud.z[v] > cloud.z[best] || (cloud.z[v] == cloud.z[best] && v < best)) best = v;
      for (std::uint32_t e = forest.offset[v]; e < forest.offset[v + 1]; ++e) {
        const std::uint32_t w = forest.adjacent[e];
        if (part[w] == UINT32_MAX) part[w] = id, stack.push_back(w);
      }
    }
    seed_of_part.push_back(best);
  }
  return seed_of_part;
}

// Turns the seed up, then walks its tree flipping each child to agree with its parent.
void propagate(io::PointCloud& cloud, const Forest& forest, std::uint32_t seed,
               std::vector<std::uint8_t>& visited) {
  if (cloud.nz[seed] < 0.0f) flip(cloud, seed);
  std::vector<std::uint32_t> stack{seed};
  visited[seed] = 1;
  while (!stack.empty()) {
    const std::uint32_t v = stack.back();
    stack.pop_back();
    for (std::uint32_t e = forest.offset[v]; e < forest.offset[v + 1]; ++e) {
      const std::uint32_t w = forest.adjacent[e];
      if (visited[w]) continue;
      visited[w] = 1;
      if (dot_normals(cloud, v, w) < 0.0) flip(cloud, w);
      stack.push_back(w);
    }
  }
}

}  // namespace

std::size_t orient_by_propagation(io::PointCloud& cloud, const NeighbourGraph& graph) {
  const Forest forest = spanning_forest(cloud.size(), weighted_edges(cloud, graph));
  std::vector<std::uint8_t> visited(cloud.size(), 0);
  const std::vector<std::uint32_t> roots = seeds(cloud, forest);
  for (const std::uint32_t seed : roots) propagate(cloud, forest, seed, visited);
  return roots.size();
}

void orient_toward(io::PointCloud& cloud, const Vec3& sensor) {
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, cloud.size(), kGrain), [&](const auto& r) {
    for (std::size_t i = r.begin(); i < r.end(); ++i) {
      const double facing = (sensor[0] - cloud.x[i]) * cloud.nx[i] +
                            (sensor[1] - cloud.y[i]) * cloud.ny[i] +
                            (sensor[2] - cloud.z[i]) * cloud.nz[i];
      if (facing < 0.0) flip(cloud, i);
    }
  });
}

std::size_t count_disagreeing(const io::PointCloud& cloud, const NeighbourGraph& graph) {
  return tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, graph.size(), kGrain), std::size_t{0},
      [&](const auto& r, std::size_t count) {
        for (std::size_t i = r.begin(); i < r.end(); ++i) {
          const std::uint32_t* row = graph.of(i);
          std::size_t against = 0, others = 0;
          for (std::size_t m = 0; m < graph.k; ++m) {
            if (row[m] == i) continue;
            ++others;
            against += dot_normals(cloud, i, row[m]) < 0.0;
          }
          count += 2 * against > others;
        }
        return count;
      },
      std::plus<>());
}

}  // namespace quadrics::reconstruction
