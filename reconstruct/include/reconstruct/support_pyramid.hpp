#pragma once
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "io/point_cloud.hpp"
#include "reconstruct/spatial_index.hpp"

namespace quadrics::reconstruction {

// Nested deterministic subsamples of a cloud, each with its own PointIndex, so the support of a
// coarse cell (hundreds of thousands of points) can be gathered as a ~1/4^L subsample without
// enumerating it. Level 0 is the cloud itself; level L holds the points whose index hashes into
// the lowest 4^-L of the hash range (so level L+1 is a subset of level L, and membership depends
// only on the point's index, never on threads or timing).
class SupportPyramid {
 public:
  // Builds the subsample levels L >= 1 that keep at least `min_level_size` points (in
  // parallel). Level 0's index, the largest, is built by build_base_index(), so the caller can
  // overlap it with work that needs only the coarse levels.
  SupportPyramid(const io::PointCloud& cloud, std::size_t min_level_size);

  void build_base_index();

  int levels() const { return int(clouds_.size()); }
  const io::PointCloud& cloud(int level) const {
    return level == 0 ? base_ : *clouds_[std::size_t(level)];
  }
  // Level 0 only after build_base_index().
  const PointIndex& index(int level) const { return *indices_[std::size_t(level)]; }

 private:
  const io::PointCloud& base_;
  std::vector<std::unique_ptr<io::PointCloud>> clouds_;  // [0] unused (level 0 is base_)
  std::vector<std::unique_ptr<PointIndex>> indices_;
};

}  // namespace quadrics::reconstruction
