#include "reconstruct/support_pyramid.hpp"

#include <tbb/parallel_for.h>

namespace quadrics::reconstruction {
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

SupportPyramid::SupportPyramid(const io::PointCloud& cloud, std::size_t min_level_size)
    : base_(cloud) {
  std::vector<std::uint8_t> level(cloud.size());
  tbb::parallel_for(std::size_t(0), cloud.size(),
                    [&](std::size_t i) { level[i] = std::uint8_t(level_of(i)); });
  std::vector<std::size_t> sizes(33, 0);  // sizes[L]: points at level L or deeper
  for (std::uint8_t l : level) ++sizes[l];
  for (int L = 31; L >= 0; --L) sizes[std::size_t(L)] += sizes[std::size_t(L) + 1];
  std::size_t count = 1;
  while (count < 32 && sizes[count] >= min_level_size) ++count;
  clouds_.resize(count);
  indices_.resize(count);
  tbb::parallel_for(std::size_t(1), count, std::size_t(1), [&](std::size_t L) {
    auto sub = std::make_unique<io::PointCloud>();
    sub->reserve(sizes[L], true);
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      if (level[i] < L) continue;
      sub->x.push_back(cloud.x[i]), sub->y.push_back(cloud.y[i]), sub->z.push_back(cloud.z[i]);
      sub->nx.push_back(cloud.nx[i]), sub->ny.push_back(cloud.ny[i]),
          sub->nz.push_back(cloud.nz[i]);
    }
    indices_[L] = std::make_unique<PointIndex>(*sub);
    clouds_[L] = std::move(sub);
  });
}

void SupportPyramid::build_base_index() {
  if (!indices_[0]) indices_[0] = std::make_unique<PointIndex>(base_);
}

}  // namespace quadrics::reconstruction
