#include "reconstruct/support_pyramid.hpp"

#include <tbb/parallel_for.h>

namespace quadrics {
namespace {

// splitmix64 finalizer: a well-mixed, platform-independent hash of a point index.
std::uint64_t mix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

// The deepest level point i belongs to: the number of leading zero bit pairs of its hash.
int level_of(std::size_t i) {
  const std::uint64_t h = mix(i);
  int level = 0;
  while (level < 31 && (h >> (62 - 2 * level)) == 0) ++level;
  return level;
}

}  // namespace

SupportPyramid::SupportPyramid(const PointCloud& cloud, std::size_t min_level_size)
    : base_(cloud) {
  std::vector<int> level(cloud.size());
  tbb::parallel_for(std::size_t(0), cloud.size(), [&](std::size_t i) { level[i] = level_of(i); });
  clouds_.emplace_back(nullptr);
  for (int L = 1;; ++L) {
    auto sub = std::make_unique<PointCloud>();
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      if (level[i] < L) continue;
      sub->x.push_back(cloud.x[i]), sub->y.push_back(cloud.y[i]), sub->z.push_back(cloud.z[i]);
      sub->nx.push_back(cloud.nx[i]), sub->ny.push_back(cloud.ny[i]), sub->nz.push_back(cloud.nz[i]);
    }
    if (sub->size() < min_level_size) break;
    clouds_.push_back(std::move(sub));
  }
  indices_.resize(clouds_.size());
  // Level 0 dominates the build; the coarser levels build alongside it.
  tbb::parallel_for(std::size_t(0), clouds_.size(), std::size_t(1), [&](std::size_t L) {
    indices_[L] = std::make_unique<PointIndex>(this->cloud(int(L)));
  });
}

}  // namespace quadrics
