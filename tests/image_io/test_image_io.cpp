#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>

#include "image_io/image_io.hpp"
#include "renderer/sampling.hpp"

namespace quadrics {
namespace {

std::filesystem::path temp_file(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("quadrics_io_" + std::to_string(::getpid()) + "_" + name);
}

renderer::Framebuffer random_framebuffer(int w, int h) {
  renderer::Framebuffer fb(w, h);
  renderer::SampleRng rng(7, 0, 0);
  for (std::size_t i = 0; i < fb.pixels(); ++i) {
    for (int c = 0; c < 3; ++c) fb.rgb[3 * i + std::size_t(c)] = 2 * rng.next();
    fb.alpha[i] = rng.next();
    const Vec3 n = Vec3(rng.next() - 0.5, rng.next() - 0.5, rng.next() - 0.5).normalized();
    for (int c = 0; c < 3; ++c) fb.normal[3 * i + std::size_t(c)] = float(n[c]);
    fb.depth[i] = i % 7 == 0 ? std::numeric_limits<float>::infinity() : 100 * rng.next();
    fb.cell[i] = i % 5 == 0 ? -1.f : float(i * 37 % 100000);
    fb.kind[i] = float(i % 3);
  }
  return fb;
}

// fb written to a temporary file `name` over `background`, read back, the file removed.
renderer::ImageFile round_trip(const renderer::Framebuffer& fb, const std::string& name,
                               const Vec3& background) {
  const auto path = temp_file(name);
  image_io::write_image(path, fb, background);
  renderer::ImageFile back = image_io::read_image(path);
  std::filesystem::remove(path);
  return back;
}

TEST(ImageIo, ExrRoundTripKeepsEveryAovChannelExactly) {
  const renderer::Framebuffer fb = random_framebuffer(37, 23);
  const renderer::ImageFile back = round_trip(fb, "aov.exr", Vec3(1, 1, 1));
  ASSERT_TRUE(back.has_alpha);
  ASSERT_TRUE(back.has_normal);
  ASSERT_TRUE(back.has_aovs);
  ASSERT_EQ(back.fb.width, 37);
  ASSERT_EQ(back.fb.height, 23);
  EXPECT_EQ(back.fb.rgb, fb.rgb);
  EXPECT_EQ(back.fb.alpha, fb.alpha);
  EXPECT_EQ(back.fb.normal, fb.normal);
  EXPECT_EQ(back.fb.depth, fb.depth);
  EXPECT_EQ(back.fb.cell, fb.cell);
  EXPECT_EQ(back.fb.kind, fb.kind);
}

TEST(ImageIo, PngIsCompositedOverTheBackgroundInSrgb) {
  renderer::Framebuffer fb(4, 1);
  // Pixel 0: empty (background), 1: opaque 18% gray, 2: half coverage of white, 3: black.
  for (int c = 0; c < 3; ++c) {
    fb.rgb[3 + std::size_t(c)] = 0.18f;
    fb.rgb[6 + std::size_t(c)] = 0.5f;
  }
  fb.alpha = {0.f, 1.f, 0.5f, 1.f};
  const renderer::ImageFile back = round_trip(fb, "c.png", Vec3(1, 0, 0));
  EXPECT_FALSE(back.has_alpha);
  EXPECT_FALSE(back.has_normal);
  EXPECT_NEAR(back.fb.rgb[0], 1.f, 1e-6);  // red background
  EXPECT_NEAR(back.fb.rgb[1], 0.f, 1e-6);
  EXPECT_NEAR(back.fb.rgb[3], renderer::srgb_encode(0.18f), 0.5 / 255);  // ~0.46, not 0.18
  EXPECT_NEAR(back.fb.rgb[6], 1.f, 0.5 / 255);                           // 0.5 + 0.5 * red
  EXPECT_NEAR(back.fb.rgb[7], renderer::srgb_encode(0.5f), 0.5 / 255);
  EXPECT_NEAR(back.fb.rgb[9], 0.f, 1e-6);
}

TEST(ImageIo, SrgbCurve) {
  EXPECT_FLOAT_EQ(renderer::srgb_encode(0), 0);
  EXPECT_FLOAT_EQ(renderer::srgb_encode(1), 1);
  EXPECT_NEAR(renderer::srgb_encode(0.18f), 0.4614f, 1e-3);
  EXPECT_NEAR(renderer::srgb_encode(0.002f), 0.02584f, 1e-5);  // the linear segment
}

TEST(ImageIo, ErrorsNameTheFile) {
  try {
    image_io::write_image("/tmp/x.bmpx", renderer::Framebuffer(1, 1), Vec3(0, 0, 0));
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/tmp/x.bmpx: unknown image format"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(image_io::read_image("/nonexistent/dir/a.exr"), std::runtime_error);
}

}  // namespace
}  // namespace quadrics
