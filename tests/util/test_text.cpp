// util/text.hpp: file-extension and double -> float conversions.
#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <filesystem>
#include <limits>

#include "util/text.hpp"

namespace quadrics {
namespace {

TEST(LowerExtension, KeepsTheDotAndLowersTheCase) {
  EXPECT_EQ(util::lower_extension("x.PLY"), ".ply");
  EXPECT_EQ(util::lower_extension("scan.Xyz"), ".xyz");
  EXPECT_EQ(util::lower_extension("dir/model.qsm"), ".qsm");
  EXPECT_EQ(util::lower_extension(std::filesystem::path("a.b") / "mesh.OfF"), ".off");
}

TEST(LowerExtension, OnlyTheLastExtensionAndNoneWithoutADot) {
  EXPECT_EQ(util::lower_extension("cloud.tar.GZ"), ".gz");
  EXPECT_EQ(util::lower_extension("Makefile"), "");
  EXPECT_EQ(util::lower_extension("dir.PLY/file"), "");  // the directory's dot does not count
  EXPECT_EQ(util::lower_extension(".hidden"), "");       // a leading dot names the file
  EXPECT_EQ(util::lower_extension(""), "");
}

TEST(NarrowToFloat, ExactInRange) {
  for (const double v : {0.0, 1.0, -2.5, 0.1, -1e-30, 3.0e38, double(FLT_MAX), -double(FLT_MAX),
                         double(FLT_MIN), double(std::numeric_limits<float>::denorm_min())})
    EXPECT_EQ(util::narrow_to_float(v), static_cast<float>(v)) << v;
  // Values float holds exactly come back exactly.
  EXPECT_EQ(double(util::narrow_to_float(0.15625)), 0.15625);
  EXPECT_EQ(double(util::narrow_to_float(16777216.0)), 16777216.0);
  EXPECT_EQ(util::narrow_to_float(double(FLT_MAX)), FLT_MAX);
  // Round to nearest: 1 + 2^-30 is 1 in float.
  EXPECT_EQ(util::narrow_to_float(1 + std::ldexp(1.0, -30)), 1.0f);
  // The sign of zero is kept.
  EXPECT_TRUE(std::signbit(util::narrow_to_float(-0.0)));
}

TEST(NarrowToFloat, BeyondFloatRangeIsInfinity) {
  const float inf = std::numeric_limits<float>::infinity();
  EXPECT_EQ(util::narrow_to_float(1e39), inf);
  EXPECT_EQ(util::narrow_to_float(-1e39), -inf);
  EXPECT_EQ(util::narrow_to_float(std::nextafter(double(FLT_MAX), INFINITY)), inf);
  EXPECT_EQ(util::narrow_to_float(-std::nextafter(double(FLT_MAX), INFINITY)), -inf);
  EXPECT_EQ(util::narrow_to_float(std::numeric_limits<double>::max()), inf);
  EXPECT_EQ(util::narrow_to_float(std::numeric_limits<double>::infinity()), inf);
  EXPECT_EQ(util::narrow_to_float(-std::numeric_limits<double>::infinity()), -inf);
}

TEST(NarrowToFloat, NanStaysNan) {
  EXPECT_TRUE(std::isnan(util::narrow_to_float(std::numeric_limits<double>::quiet_NaN())));
  EXPECT_TRUE(std::isnan(util::narrow_to_float(-std::numeric_limits<double>::quiet_NaN())));
  EXPECT_TRUE(std::isnan(util::narrow_to_float(std::nan(""))));
}

}  // namespace
}  // namespace quadrics
