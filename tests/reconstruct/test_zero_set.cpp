#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "reconstruct/zero_set.hpp"

namespace quadrics {
namespace {

// x^2 + y^2 + z^2 - r^2 about `center`, in a frame scaled by 1/scale.
core::ClippedQuadric sphere(const Vec3& center, double r, double scale) {
  core::ClippedQuadric q;
  q.frame.center = center;
  q.frame.inv_scale = 1 / scale;
  q.quadric.c = {1, 0, 0, 0, 1, 0, 0, 1, 0, -(r / scale) * (r / scale)};
  q.kind = core::CellKind::General;
  return q;
}

TEST(ZeroSet, SamplesLieOnTheSurfaceInsideTheBox) {
  const Vec3 c{0.5, 0.5, 0.5};
  const core::ClippedQuadric q = sphere(c, 0.3, 0.25);
  const Box3 box{{0.5, 0.5, 0.5}, {0.9, 0.9, 0.9}};  // an eighth of the sphere
  std::vector<Vec3> samples;
  reconstruction::sample_zero_set(q, box, 6, samples);
  // Each axis' lines through the octant's 6 x 6 grid that meet the sphere (15: u^2 + v^2 <=
  // 0.09 at offsets 0.4 (i + 1/2) / 6) cross it once.
  ASSERT_EQ(samples.size(), 3u * 15u);
  for (const Vec3& p : samples) {
    EXPECT_NEAR((p - c).norm(), 0.3, 1e-12);
    for (int a = 0; a < 3; ++a) {
      EXPECT_GE(p[a], box.lo[a] - 1e-15);
      EXPECT_LE(p[a], box.hi[a] + 1e-15);
    }
  }
}

TEST(ZeroSet, BothRootsOfALineAndNoneOutside) {
  const core::ClippedQuadric q = sphere({0.5, 0.5, 0.5}, 0.3, 1.0);
  std::vector<Vec3> samples;
  // The box holds the whole sphere: each line through it that meets it crosses it twice.
  reconstruction::sample_zero_set(q, Box3{{0, 0, 0}, {1, 1, 1}}, 4, samples);
  EXPECT_EQ(samples.size() % 2, 0u);
  EXPECT_EQ(samples.size(), 3u * 4u * 2u);  // the 4 central lines of 16 per axis
  samples.clear();
  reconstruction::sample_zero_set(q, Box3{{0.0, 0.0, 0.0}, {0.2, 0.2, 0.2}}, 8, samples);
  EXPECT_TRUE(samples.empty());  // the corner box misses the sphere
}

}  // namespace
}  // namespace quadrics
