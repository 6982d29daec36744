#include <gtest/gtest.h>

#include <numeric>
#include <vector>

#include "reconstruct/subdivision.hpp"

namespace quadrics {
namespace {

io::PointCloud line_cloud(const std::vector<float>& xs) {
  io::PointCloud c;
  for (float x : xs) c.x.push_back(x), c.y.push_back(0.5f), c.z.push_back(0.5f);
  return c;
}

TEST(Split, SpatialMedianHalvesTheLongestAxis) {
  const Box3 box{{0, 0, 0}, {0.5, 1, 0.25}};
  const io::PointCloud cloud = line_cloud({0.1f});
  const std::vector<std::uint32_t> ids{0};
  const reconstruction::SplitPlane plane =
      reconstruction::choose_split(core::SplitRule::Median, box, cloud, ids);
  EXPECT_EQ(plane.axis, 1);
  EXPECT_DOUBLE_EQ(plane.position, 0.5);
  const auto [low, high] = reconstruction::split_box(box, plane);
  EXPECT_DOUBLE_EQ(low.hi[1], 0.5);
  EXPECT_DOUBLE_EQ(high.lo[1], 0.5);
  EXPECT_DOUBLE_EQ(low.lo[1], 0);
  EXPECT_DOUBLE_EQ(high.hi[1], 1);
}

TEST(Split, PointMedianBalancesThePoints) {
  const Box3 box{{0, 0, 0}, {1, 1, 1}};
  const io::PointCloud cloud = line_cloud({0.9f, 0.1f, 0.2f, 0.15f, 0.3f, 0.05f});
  std::vector<std::uint32_t> ids(cloud.size());
  std::iota(ids.begin(), ids.end(), 0u);
  const reconstruction::SplitPlane plane =
      reconstruction::choose_split(core::SplitRule::PointMedian, box, cloud, ids);
  EXPECT_EQ(plane.axis, 0);
  EXPECT_FLOAT_EQ(float(plane.position), 0.2f);
  const std::size_t low = reconstruction::partition_points(cloud, ids, plane);
  EXPECT_EQ(low, 3u);
  for (std::size_t i = 0; i < ids.size(); ++i) EXPECT_EQ(cloud.x[ids[i]] < plane.position, i < low);
  // Stable: the order within each side is the input order.
  EXPECT_EQ(ids[0], 1u);
  EXPECT_EQ(ids[1], 3u);
  EXPECT_EQ(ids[2], 5u);
}

TEST(Split, PointMedianOnAFaceFallsBackToTheSpatialMedian) {
  const Box3 box{{0, 0, 0}, {1, 1, 1}};
  const io::PointCloud cloud = line_cloud({0.0f, 0.0f, 0.0f});
  std::vector<std::uint32_t> ids{0, 1, 2};
  const reconstruction::SplitPlane plane =
      reconstruction::choose_split(core::SplitRule::PointMedian, box, cloud, ids);
  EXPECT_DOUBLE_EQ(plane.position, 0.5);
}

}  // namespace
}  // namespace quadrics
