#include "reconstruct/spatial_index.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>
#include <algorithm>
#include <cmath>
#include <limits>
#include <nanoflann.hpp>
#include <stdexcept>
#include <string>

#include "reconstruct/morton.hpp"
#include "util/error.hpp"

namespace quadrics::reconstruction {
namespace {

// nanoflann's view of the points: an interleaved copy, so a distance test touches one cache
// line instead of three. After the build the copy is permuted into the tree's leaf order and
// the tree's own permutation reset to identity, so each leaf reads contiguous memory;
// `original` maps tree slots back to cloud indices.
struct TreePoints {
  std::vector<float> xyz;
  std::vector<std::uint32_t> original;

  std::size_t kdtree_get_point_count() const { return xyz.size() / 3; }
  float kdtree_get_pt(std::uint32_t slot, std::size_t dim) const { return xyz[3 * slot + dim]; }
  template <class BBox>
  bool kdtree_get_bbox(BBox& box) const {
    for (std::size_t d = 0; d < 3; ++d) box[d].low = box[d].high = xyz[d];
    for (std::size_t i = 0; i < xyz.size(); i += 3) {
      for (std::size_t d = 0; d < 3; ++d) {
        box[d].low = std::min(box[d].low, xyz[i + d]);
        box[d].high = std::max(box[d].high, xyz[i + d]);
      }
    }
    return true;
  }
};

using Metric = nanoflann::L2_Simple_Adaptor<float, TreePoints, float, std::uint32_t>;
using KdTree = nanoflann::KDTreeSingleIndexAdaptor<Metric, TreePoints, 3, std::uint32_t>;

// nanoflann only offers a point whose distance is strictly below worstDist(), so reporting the
// next float above the current bound lets exact ties reach the result sets, which then decide
// by (distance, index): the answer does not depend on the tree's traversal order.
float just_above(float bound) {
  return std::nextafter(bound, std::numeric_limits<float>::infinity());
}

// Up to this k, keeping the result sorted by insertion beats a heap.
constexpr std::size_t kInsertionSortLimit = 48;

// The k smallest (squared distance, index) pairs, kept sorted in caller-owned arrays.
class NearestResult {
 public:
  NearestResult(std::size_t k, const std::uint32_t* original, std::uint32_t* indices,
                float* distances)
      : capacity_(k), original_(original), indices_(indices), distances_(distances) {}

  std::size_t size() const { return count_; }
  bool full() const { return count_ == capacity_; }
  float worstDist() const { return bound_; }
  bool addPoint(float distance, std::uint32_t tree_slot) {
    const std::uint32_t index = original_[tree_slot];
    std::size_t slot;
    if (count_ < capacity_) {
      slot = count_++;
    } else if (precedes(distance, index, capacity_ - 1)) {
      slot = capacity_ - 1;
    } else {
      return true;
    }
    while (slot > 0 && precedes(distance, index, slot - 1)) {
      indices_[slot] = indices_[slot - 1];
      distances_[slot] = distances_[slot - 1];
      --slot;
    }
    indices_[slot] = index;
    distances_[slot] = distance;
    if (full()) bound_ = just_above(distances_[capacity_ - 1]);
    return true;
  }

 private:
  bool precedes(float distance, std::uint32_t index, std::size_t slot) const {
    return distance < distances_[slot] || (distance == distances_[slot] && index < indices_[slot]);
  }

  std::size_t capacity_;
  const std::uint32_t* original_;
  std::uint32_t* indices_;
  float* distances_;
  std::size_t count_ = 0;
  float bound_ = std::numeric_limits<float>::infinity();
};

// The same answer for large k: a max-heap, so each offered point costs O(log k), not O(k).
class HeapNearestResult {
 public:
  HeapNearestResult(std::size_t k, const std::uint32_t* original)
      : capacity_(k), original_(original) {
    heap_.reserve(k);
  }

  std::size_t size() const { return heap_.size(); }
  bool full() const { return heap_.size() == capacity_; }
  float worstDist() const { return bound_; }
  bool addPoint(float distance, std::uint32_t tree_slot) {
    const std::pair<float, std::uint32_t> candidate{distance, original_[tree_slot]};
    if (!full()) {
      heap_.push_back(candidate);
      std::push_heap(heap_.begin(), heap_.end());
    } else if (candidate < heap_.front()) {
      std::pop_heap(heap_.begin(), heap_.end());
      heap_.back() = candidate;
      std::push_heap(heap_.begin(), heap_.end());
    } else {
      return true;
    }
    if (full()) bound_ = just_above(heap_.front().first);
    return true;
  }
  void write_sorted(std::vector<std::uint32_t>& indices, std::vector<float>& distances) {
    std::sort_heap(heap_.begin(), heap_.end());
    indices.resize(heap_.size());
    distances.resize(heap_.size());
    for (std::size_t i = 0; i < heap_.size(); ++i) {
      distances[i] = heap_[i].first;
      indices[i] = heap_[i].second;
    }
  }

 private:
  std::size_t capacity_;
  const std::uint32_t* original_;
  std::vector<std::pair<float, std::uint32_t>> heap_;
  float bound_ = std::numeric_limits<float>::infinity();
};

// Every index whose squared distance is at most `bound` (inclusive, unlike nanoflann's own).
class RadiusResult {
 public:
  RadiusResult(float bound, const std::uint32_t* original, std::vector<std::uint32_t>& out)
      : bound_(bound), search_bound_(just_above(bound)), original_(original), out_(out) {}

  std::size_t size() const { return out_.size(); }
  bool full() const { return true; }
  float worstDist() const { return search_bound_; }
  bool addPoint(float distance, std::uint32_t tree_slot) {
    if (distance <= bound_) out_.push_back(original_[tree_slot]);
    return true;
  }

 private:
  float bound_;
  float search_bound_;
  const std::uint32_t* original_;
  std::vector<std::uint32_t>& out_;
};

std::array<float, 3> to_float(const Vec3& p) {
  return {static_cast<float>(p[0]), static_cast<float>(p[1]), static_cast<float>(p[2])};
}

}  // namespace

// Cloud indices sorted along a Morton curve of their bounding box. Building the tree from
// points already in a space-filling-curve order keeps its partition passes in cache: measured
// about 2x faster on 5M points than building from the input order.
std::vector<std::uint32_t> curve_order(const io::PointCloud& cloud) {
  const std::size_t n = cloud.size();
  if (n == 0) return {};
  std::array<float, 3> lo{}, scale{};
  const std::array<const std::vector<float>*, 3> axes{&cloud.x, &cloud.y, &cloud.z};
  for (std::size_t d = 0; d < 3; ++d) {
    const auto [min, max] = std::minmax_element(axes[d]->begin(), axes[d]->end());
    lo[d] = *min;
    const float extent = *max - *min;
    scale[d] = extent > 0.0f ? 2097151.0f / extent : 0.0f;
  }
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed(n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n), [&](const auto& range) {
    for (std::size_t i = range.begin(); i < range.end(); ++i) {
      std::uint64_t code = 0;
      for (std::size_t d = 0; d < 3; ++d) {
        const float cell = std::clamp(((*axes[d])[i] - lo[d]) * scale[d], 0.0f, 2097151.0f);
        code |= spread_bits(static_cast<std::uint64_t>(cell)) << d;
      }
      keyed[i] = {code, static_cast<std::uint32_t>(i)};
    }
  });
  tbb::parallel_sort(keyed.begin(), keyed.end());  // keys are unique: a deterministic order
  std::vector<std::uint32_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = keyed[i].second;
  return order;
}

TreePoints points_in_morton_order(const io::PointCloud& cloud) {
  TreePoints points;
  points.original = curve_order(cloud);
  points.xyz.resize(3 * cloud.size());
  for (std::size_t j = 0; j < cloud.size(); ++j) {
    const std::uint32_t i = points.original[j];
    points.xyz[3 * j] = cloud.x[i];
    points.xyz[3 * j + 1] = cloud.y[i];
    points.xyz[3 * j + 2] = cloud.z[i];
  }
  return points;
}

struct PointIndex::Impl {
  TreePoints points;
  KdTree tree;

  explicit Impl(const io::PointCloud& cloud)
      : points(points_in_morton_order(cloud)),
        // Leaves of 16 points: measured faster to build and query for k = 16 than the default 10.
        tree(3, points, nanoflann::KDTreeSingleIndexAdaptorParams(16)) {
    move_points_into_leaf_order();
  }

  void move_points_into_leaf_order() {
    auto& slots = tree.vAcc;
    std::vector<float> ordered(points.xyz.size());
    for (std::size_t j = 0; j < slots.size(); ++j)
      for (std::size_t d = 0; d < 3; ++d) ordered[3 * j + d] = points.xyz[3 * slots[j] + d];
    points.xyz = std::move(ordered);
    std::vector<std::uint32_t> original(slots.size());
    for (std::size_t j = 0; j < slots.size(); ++j) original[j] = points.original[slots[j]];
    points.original = std::move(original);
    for (std::size_t j = 0; j < slots.size(); ++j) slots[j] = static_cast<std::uint32_t>(j);
  }
};

namespace {
// Ascending, by bytes (least significant first), skipping bytes every index shares: a support
// of a thousand indices sorts several times faster than by comparisons, which took a tenth of
// a reconstruction.
void sort_indices(std::vector<std::uint32_t>& ids) {
  if (ids.size() < 64) {
    std::sort(ids.begin(), ids.end());
    return;
  }
  std::uint32_t all_or = 0, all_and = ~0u;
  for (const std::uint32_t i : ids) all_or |= i, all_and &= i;
  std::vector<std::uint32_t> scratch(ids.size());
  for (int shift = 0; shift < 32; shift += 8) {
    if ((((all_or ^ all_and) >> shift) & 0xff) == 0) continue;  // one value of this byte
    std::size_t start[257] = {};
    for (const std::uint32_t i : ids) ++start[((i >> shift) & 0xff) + 1];
    for (int b = 0; b < 256; ++b) start[b + 1] += start[b];
    for (const std::uint32_t i : ids) scratch[start[(i >> shift) & 0xff]++] = i;
    ids.swap(scratch);
  }
}
}  // namespace

PointIndex::PointIndex(const io::PointCloud& cloud) {
  if (cloud.size() > std::numeric_limits<std::uint32_t>::max())
    quadrics::fail("point index", "" + std::to_string(cloud.size()) +
                                      " points exceed the 2^32 - 1 an index can address");
  impl_ = std::make_unique<Impl>(cloud);
}
PointIndex::~PointIndex() = default;
PointIndex::PointIndex(PointIndex&&) noexcept = default;
PointIndex& PointIndex::operator=(PointIndex&&) noexcept = default;

std::vector<std::uint32_t> morton_order(const io::PointCloud& cloud) { return curve_order(cloud); }

std::size_t PointIndex::size() const { return impl_->points.original.size(); }

const std::vector<std::uint32_t>& PointIndex::locality_order() const {
  return impl_->points.original;
}

void PointIndex::within_radius(const Vec3& center, double radius,
                               std::vector<std::uint32_t>& out) const {
  out.clear();
  if (!(radius >= 0.0) || size() == 0) return;
  const auto query = to_float(center);
  RadiusResult result(static_cast<float>(radius * radius), impl_->points.original.data(), out);
  impl_->tree.findNeighbors(result, query.data(), nanoflann::SearchParams());
  sort_indices(out);
}

void PointIndex::nearest(const Vec3& center, std::size_t k, std::vector<std::uint32_t>& indices,
                         std::vector<float>& squared_distances) const {
  k = std::min(k, size());
  indices.resize(k);
  squared_distances.resize(k);
  if (k == 0) return;
  const auto query = to_float(center);
  if (k > kInsertionSortLimit) {
    HeapNearestResult result(k, impl_->points.original.data());
    impl_->tree.findNeighbors(result, query.data(), nanoflann::SearchParams());
    result.write_sorted(indices, squared_distances);
    return;
  }
  NearestResult result(k, impl_->points.original.data(), indices.data(), squared_distances.data());
  impl_->tree.findNeighbors(result, query.data(), nanoflann::SearchParams());
  indices.resize(result.size());
  squared_distances.resize(result.size());
}

}  // namespace quadrics::reconstruction
