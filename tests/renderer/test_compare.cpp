#include <gtest/gtest.h>

#include <cmath>

#include "renderer/compare.hpp"

namespace quadrics {
namespace {

renderer::ImageFile disc(int size, double radius, double cx) {
  renderer::ImageFile f;
  f.fb = renderer::Framebuffer(size, size);
  f.has_alpha = f.has_normal = true;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const auto i = std::size_t(y * size + x);
      if (std::hypot(x + 0.5 - cx, y + 0.5 - size / 2.0) > radius) continue;
      f.fb.alpha[i] = 1;
      f.fb.normal[3 * i + 2] = 1;
      for (int c = 0; c < 3; ++c) f.fb.rgb[3 * i + std::size_t(c)] = 0.5f;
    }
  return f;
}

TEST(Compare, IdenticalImagesAgreeExactly) {
  const renderer::ImageFile a = disc(64, 20, 32);
  const renderer::CompareResult r = compare_images(a, a);
  EXPECT_EQ(r.holes, 0u);
  EXPECT_EQ(r.extras, 0u);
  EXPECT_GT(r.covered_b, 1000u);
  EXPECT_TRUE(std::isinf(r.psnr));
  EXPECT_DOUBLE_EQ(r.max_normal_angle, 0);
}

TEST(Compare, ShiftedDiscGivesHolesAndExtras) {
  const renderer::ImageFile a = disc(64, 20, 34), b = disc(64, 20, 32);
  const renderer::CompareResult r = compare_images(a, b);
  EXPECT_GT(r.holes, 0u);
  EXPECT_EQ(r.holes, r.extras);  // a shift loses on one side what it gains on the other
  EXPECT_NEAR(r.hole_fraction, double(r.holes) / double(r.covered_b), 1e-12);
  EXPECT_LT(r.psnr, 30);
}

TEST(Compare, NormalAnglesOnCommonPixels) {
  renderer::ImageFile a = disc(32, 10, 16);
  const renderer::ImageFile b = a;
  for (std::size_t i = 0; i < a.fb.pixels(); ++i)
    if (a.fb.alpha[i] > 0)
      a.fb.normal[3 * i] = 1, a.fb.normal[3 * i + 2] = 1;  // 45 degrees, unnormalized
  const renderer::CompareResult r = compare_images(a, b);
  EXPECT_NEAR(r.mean_normal_angle, 45, 1e-4);
  EXPECT_NEAR(r.max_normal_angle, 45, 1e-4);
  EXPECT_EQ(r.normal_pixels, r.covered_b);
}

TEST(Compare, SizeMismatchIsAnError) {
  EXPECT_THROW(renderer::compare_images(disc(8, 2, 4), disc(9, 2, 4)), std::runtime_error);
}

}  // namespace
}  // namespace quadrics
