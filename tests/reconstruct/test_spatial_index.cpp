// PointIndex against brute force on random clouds, with duplicates, ties and k > n.
#include <gtest/gtest.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <random>

#include "reconstruct/spatial_index.hpp"

namespace quadrics {
namespace {

// The same float arithmetic the index documents: float query, ((dx² + dy²) + dz²).
float squared_distance(const io::PointCloud& c, std::size_t i, const Vec3& q) {
  const float dx = static_cast<float>(q[0]) - c.x[i];
  const float dy = static_cast<float>(q[1]) - c.y[i];
  const float dz = static_cast<float>(q[2]) - c.z[i];
  return dx * dx + dy * dy + dz * dz;
}

std::vector<std::uint32_t> brute_radius(const io::PointCloud& c, const Vec3& q, double r) {
  std::vector<std::uint32_t> out;
  const float bound = static_cast<float>(r * r);
  for (std::size_t i = 0; i < c.size(); ++i)
    if (squared_distance(c, i, q) <= bound) out.push_back(static_cast<std::uint32_t>(i));
  return out;
}

// All points by (squared distance, index): the k nearest are its first k entries.
std::vector<std::pair<float, std::uint32_t>> brute_ranking(const io::PointCloud& c, const Vec3& q) {
  std::vector<std::pair<float, std::uint32_t>> all;
  for (std::size_t i = 0; i < c.size(); ++i)
    all.emplace_back(squared_distance(c, i, q), static_cast<std::uint32_t>(i));
  std::sort(all.begin(), all.end());
  return all;
}

// Random points, with every fifth one an exact copy of an earlier point, and some on a coarse
// grid so that equal distances occur.
io::PointCloud random_cloud(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::uniform_int_distribution<int> grid(-3, 3);
  io::PointCloud c;
  for (std::size_t i = 0; i < n; ++i) {
    if (i > 0 && i % 5 == 0) {
      const std::size_t j = std::uniform_int_distribution<std::size_t>(0, i - 1)(rng);
      c.x.push_back(c.x[j]), c.y.push_back(c.y[j]), c.z.push_back(c.z[j]);
    } else if (i % 7 == 0) {
      c.x.push_back(grid(rng) * 0.25f), c.y.push_back(grid(rng) * 0.25f),
          c.z.push_back(grid(rng) * 0.25f);
    } else {
      c.x.push_back(u(rng)), c.y.push_back(u(rng)), c.z.push_back(u(rng));
    }
  }
  return c;
}

std::vector<Vec3> queries(const io::PointCloud& c, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.2, 1.2);
  std::vector<Vec3> q;
  for (int i = 0; i < 100; ++i) q.push_back({u(rng), u(rng), u(rng)});
  for (std::size_t i = 0; i < c.size(); i += std::max<std::size_t>(1, c.size() / 100))
    q.push_back(c.point(i));     // on cloud points: zero distances, duplicates
  q.push_back({0.0, 0.0, 0.0});  // a grid node: many exact ties
  q.push_back({0.125, 0.125, 0.125});
  return q;
}

class PointIndexVsBruteForce : public ::testing::TestWithParam<std::size_t> {};

TEST_P(PointIndexVsBruteForce, NearestMatchesIncludingTiesAndKAboveN) {
  const io::PointCloud cloud = random_cloud(GetParam(), 7u + static_cast<unsigned>(GetParam()));
  const reconstruction::PointIndex index(cloud);
  ASSERT_EQ(index.size(), cloud.size());
  std::vector<std::uint32_t> ids;
  std::vector<float> d2;
  for (const auto& q : queries(cloud, 3)) {
    const auto ranking = brute_ranking(cloud, q);
    for (std::size_t k : {std::size_t{0}, std::size_t{1}, std::size_t{5}, std::size_t{16},
                          std::size_t{40}, std::size_t{100}, cloud.size() + 10}) {
      index.nearest(q, k, ids, d2);
      ASSERT_EQ(ids.size(), std::min(k, cloud.size())) << "k=" << k;
      ASSERT_EQ(d2.size(), ids.size());
      for (std::size_t i = 0; i < ids.size(); ++i) {
        ASSERT_EQ(ids[i], ranking[i].second) << "k=" << k << " rank " << i;
        ASSERT_EQ(d2[i], ranking[i].first) << "k=" << k << " rank " << i;
      }
    }
  }
}

TEST_P(PointIndexVsBruteForce, WithinRadiusMatchesAscending) {
  const io::PointCloud cloud = random_cloud(GetParam(), 11u + static_cast<unsigned>(GetParam()));
  const reconstruction::PointIndex index(cloud);
  std::vector<std::uint32_t> ids;
  for (const auto& q : queries(cloud, 5)) {
    for (double r : {0.0, 0.05, 0.25, 0.5, 3.0}) {  // 0.25: points exactly on the sphere
      index.within_radius(q, r, ids);
      ASSERT_EQ(ids, brute_radius(cloud, q, r)) << "r=" << r;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Sizes, PointIndexVsBruteForce,
                         ::testing::Values(std::size_t{1}, std::size_t{2}, std::size_t{17},
                                           std::size_t{1000}, std::size_t{8000}));

TEST(PointIndex, EmptyCloudAnswersNothing) {
  const io::PointCloud cloud;
  const reconstruction::PointIndex index(cloud);
  std::vector<std::uint32_t> ids{1, 2};
  std::vector<float> d2{1.0f};
  index.nearest({0, 0, 0}, 4, ids, d2);
  EXPECT_TRUE(ids.empty());
  EXPECT_TRUE(d2.empty());
  index.within_radius({0, 0, 0}, 1.0, ids);
  EXPECT_TRUE(ids.empty());
}

TEST(PointIndex, AllPointsIdenticalBreaksTiesByIndex) {
  io::PointCloud cloud;
  for (int i = 0; i < 100; ++i) cloud.x.push_back(1), cloud.y.push_back(2), cloud.z.push_back(3);
  const reconstruction::PointIndex index(cloud);
  std::vector<std::uint32_t> ids;
  std::vector<float> d2;
  index.nearest({1, 2, 3}, 10, ids, d2);
  ASSERT_EQ(ids.size(), 10u);
  for (std::uint32_t i = 0; i < 10; ++i) EXPECT_EQ(ids[i], i);
  index.within_radius({1, 2, 3}, 0.0, ids);
  EXPECT_EQ(ids.size(), 100u);
  index.within_radius({1, 2, 3.5}, 0.25, ids);
  EXPECT_TRUE(ids.empty());
}

TEST(PointIndex, NegativeRadiusIsEmpty) {
  const io::PointCloud cloud = random_cloud(50, 1);
  const reconstruction::PointIndex index(cloud);
  std::vector<std::uint32_t> ids;
  index.within_radius(cloud.point(0), -1.0, ids);
  EXPECT_TRUE(ids.empty());
}

TEST(PointIndex, ConcurrentQueriesAgreeWithSerial) {
  const io::PointCloud cloud = random_cloud(50000, 2);
  const reconstruction::PointIndex index(cloud);
  const std::size_t n = cloud.size(), k = 12;
  std::vector<std::uint32_t> serial(n * k), parallel(n * k);
  std::vector<std::uint32_t> ids;
  std::vector<float> d2;
  for (std::size_t i = 0; i < n; ++i) {
    index.nearest(cloud.point(i), k, ids, d2);
    std::copy(ids.begin(), ids.end(), serial.begin() + i * k);
  }
  tbb::parallel_for(std::size_t{0}, n, [&](std::size_t i) {
    std::vector<std::uint32_t> local_ids;
    std::vector<float> local_d2;
    index.nearest(cloud.point(i), k, local_ids, local_d2);
    std::copy(local_ids.begin(), local_ids.end(), parallel.begin() + i * k);
  });
  EXPECT_EQ(serial, parallel);
}

TEST(PointIndex, MovedIndexStillAnswers) {
  const io::PointCloud cloud = random_cloud(300, 4);
  reconstruction::PointIndex a(cloud);
  reconstruction::PointIndex b = std::move(a);
  std::vector<std::uint32_t> ids;
  std::vector<float> d2;
  b.nearest(cloud.point(10), 3, ids, d2);
  ASSERT_EQ(ids.size(), 3u);
  EXPECT_EQ(d2[0], 0.0f);
}

}  // namespace
}  // namespace quadrics
