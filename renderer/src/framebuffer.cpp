// The framebuffer's storage, the sRGB curve and the output-path check; reading and writing the
// files is image_io's (the only code that links OpenImageIO).
#include "renderer/framebuffer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "util/error.hpp"
#include "util/text.hpp"

namespace quadrics::renderer {

Framebuffer::Framebuffer(int w, int h)
    : width(w),
      height(h),
      rgb(pixels() * 3),
      alpha(pixels()),
      normal(pixels() * 3),
      depth(pixels()),
      cell(pixels()),
      kind(pixels()) {
  for (std::size_t i = 0; i < pixels(); ++i) set_empty(i);
}

void Framebuffer::set_empty(std::size_t i) {
  for (std::size_t c = 0; c < 3; ++c) rgb[3 * i + c] = 0, normal[3 * i + c] = 0;
  alpha[i] = 0;
  depth[i] = std::numeric_limits<float>::infinity();
  cell[i] = -1;
  kind[i] = 0;
}

float srgb_encode(float x) {
  x = std::clamp(x, 0.f, 1.f);
  return x <= 0.0031308f ? 12.92f * x : 1.055f * std::pow(x, 1 / 2.4f) - 0.055f;
}

void check_image_path(const std::filesystem::path& path) {
  const std::string ext = util::lower_extension(path);
  if (ext != ".exr" && ext != ".png" && ext != ".jpg" && ext != ".jpeg")
    fail(path.string(), "unknown image format '" + ext + "' (expected .png, .jpg or .exr)");
}

}  // namespace quadrics::renderer
