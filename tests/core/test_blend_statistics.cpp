// What a blend is made of (region_statistics) and how far neighbouring cells disagree at their
// shared faces (face_disagreement), on hand-built plane cells with known answers.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <numeric>
#include <vector>

#include "quadric_core/blend_statistics.hpp"
#include "quadric_core/cell_set.hpp"
#include "test_support/analytic_models.hpp"

namespace quadrics {
namespace {

using test::plane_cell;

const Box3 kLeft{{0, 0, 0}, {1, 1, 1}}, kRight{{1, 0, 0}, {2, 1, 1}};
const Vec3 kUp{0, 0, 1};

Vec3 tilted(double degrees) {  // kUp turned about y toward +x
  const double a = degrees * std::numbers::pi / 180;
  return {std::sin(a), 0, std::cos(a)};
}

TEST(FaceDisagreement, TheAngleAndStepOfTwoPlanesMeetingAtTheirFace) {
  // z = 0.5 on the left; on the right a plane tilted by 10 degrees through (1, y, 0.51). On the
  // face x = 1 the grid row z = 0.5 is the only one near the surface: there the angle is 10
  // degrees and the step is the right plane's |G| = cos(10 deg) * 0.01 (the extent is 1).
  const Vec3 n = tilted(10);
  const std::vector<core::LeafCell> cells{plane_cell(kLeft, kUp, 0.5),
                                          plane_cell(kRight, n, n.dot(Vec3{1, 0, 0.51}))};
  const core::FaceDisagreement d = core::face_disagreement(cells);
  ASSERT_EQ(d.angles_deg.size(), 1u);
  EXPECT_NEAR(d.angles_deg[0], 10.0, 1e-9);
  EXPECT_NEAR(d.steps[0], std::cos(10 * std::numbers::pi / 180) * 0.01, 1e-12);
}

TEST(FaceDisagreement, AgreeingPlanesGiveZero) {
  const std::vector<core::LeafCell> cells{plane_cell(kLeft, kUp, 0.5),
                                          plane_cell(kRight, kUp, 0.5)};
  const core::FaceDisagreement d = core::face_disagreement(cells);
  ASSERT_EQ(d.angles_deg.size(), 1u);
  EXPECT_NEAR(d.angles_deg[0], 0.0, 1e-6);  // acos near 1 loses half the digits
  EXPECT_NEAR(d.steps[0], 0.0, 1e-12);
}

TEST(FaceDisagreement, SkipsFacesTheSurfaceDoesNotCrossAndFillers) {
  // The surface at z = 0.5 crosses neither the face z = 1 between the lower and the upper cell
  // nor (a filler) the face x = 1: no pair counts.
  const std::vector<core::LeafCell> cells{plane_cell(kLeft, kUp, 0.5),
                                          plane_cell({{0, 0, 1}, {1, 1, 2}}, kUp, 0.5),
                                          plane_cell(kRight, kUp, 0.5, core::CellKind::Filler)};
  EXPECT_TRUE(core::face_disagreement(cells).angles_deg.empty());
}

TEST(RegionStatistics, CountsEveryRegionOnceByWeighersAndDegree) {
  const std::vector<core::LeafCell> one{plane_cell(kLeft, kUp, 0.5)};
  const core::CellSet single(one, core::ModelTransform());
  const core::RegionStatistics s = core::region_statistics(*single.blend(), single.cells());
  EXPECT_EQ(s.regions, single.blend()->regions().size());
  ASSERT_EQ(s.by_weighers.size(), 2u);  // a lone cell: its own quadric everywhere
  EXPECT_EQ(s.by_weighers[1], s.regions);
  EXPECT_EQ(s.by_degree[0], s.regions);

  // Two cells across x = 1: in the middle of the face (y, z in both inner boxes' range
  // [0.4, 0.6]) only the x ramps weigh, degree 5; where the surface also meets the root box's
  // bands along y, the weights ramp on two axes, degree 8.
  const std::vector<core::LeafCell> two{plane_cell(kLeft, kUp, 0.5), plane_cell(kRight, kUp, 0.5)};
  const core::CellSet pair(two, core::ModelTransform());
  const core::RegionStatistics p = core::region_statistics(*pair.blend(), pair.cells());
  EXPECT_EQ(p.regions, pair.blend()->regions().size());
  EXPECT_EQ(std::accumulate(p.by_weighers.begin(), p.by_weighers.end(), std::size_t(0)), p.regions);
  EXPECT_EQ(std::accumulate(p.by_degree.begin(), p.by_degree.end(), std::size_t(0)), p.regions);
  ASSERT_EQ(p.by_weighers.size(), 3u);
  EXPECT_GT(p.by_weighers[2], 0u);
  EXPECT_GT(p.by_degree[1], 0u);
  EXPECT_GT(p.by_degree[2], 0u);
}

TEST(Quantile, NearestRankAndEmpty) {
  const std::vector<double> v{1, 2, 3, 4, 5};
  EXPECT_EQ(core::quantile(v, 0), 1);
  EXPECT_EQ(core::quantile(v, 0.5), 3);
  EXPECT_EQ(core::quantile(v, 1), 5);
  EXPECT_TRUE(std::isnan(core::quantile(std::vector<double>{}, 0.5)));
}

}  // namespace
}  // namespace quadrics
