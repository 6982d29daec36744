// Two renders of one view compared pixel by pixel: coverage, normals and color
// (`quadrics compare`; renders of a model against renders of its ground-truth mesh).
#include "renderer/compare.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "util/error.hpp"

namespace quadrics::renderer {

namespace {

// Channel c of pixel i in [0, 1]. With `as_display`, a linear EXR value is composited over its
// background and sRGB encoded, as the render's PNG holds it: so an EXR and a PNG of one render
// compare in one colour space (they gave 2.7 dB, linear against encoded).
float colour(const ImageFile& f, std::size_t i, int c, bool as_display) {
  const float v = f.fb.rgb[3 * i + std::size_t(c)];
  if (!as_display || f.display_encoded) return std::clamp(v, 0.f, 1.f);
  return srgb_encode(v + (1 - f.fb.alpha[i]) * float(f.background[c]));
}

}  // namespace

// A pixel is covered when at least half its samples hit (alpha >= 0.5). Normal angles are taken
// where both cover and both normals are of length >= 0.5 (a pixel whose samples' normals cancel
// has none). Color is clamped to [0, 1], the range whose peak of 1 PSNR assumes (EXR holds more).
CompareResult compare_images(const ImageFile& a, const ImageFile& b) {
  if (a.fb.width != b.fb.width || a.fb.height != b.fb.height)
    fail("compare", "image sizes differ (" + std::to_string(a.fb.width) + "x" +
                        std::to_string(a.fb.height) + " vs " + std::to_string(b.fb.width) + "x" +
                        std::to_string(b.fb.height) + ")");
  CompareResult r;
  r.pixels = a.fb.pixels();
  r.has_coverage = a.has_alpha && b.has_alpha;
  r.has_normals = a.has_normal && b.has_normal;
  r.display_colours = a.display_encoded || b.display_encoded;
  double squared = 0, angle_sum = 0;
  for (std::size_t i = 0; i < r.pixels; ++i) {
    for (int c = 0; c < 3; ++c) {
      const double d = colour(a, i, c, r.display_colours) - colour(b, i, c, r.display_colours);
      squared += d * d;
    }
    if (!r.has_coverage) continue;
    const bool ca = a.fb.alpha[i] >= 0.5f, cb = b.fb.alpha[i] >= 0.5f;
    r.covered_a += ca, r.covered_b += cb;
    r.holes += cb && !ca;
    r.extras += ca && !cb;
    if (!(ca && cb && r.has_normals)) continue;
    const Vec3 na = Eigen::Vector3f(&a.fb.normal[3 * i]).cast<double>();
    const Vec3 nb = Eigen::Vector3f(&b.fb.normal[3 * i]).cast<double>();
    if (na.norm() < 0.5 || nb.norm() < 0.5) continue;
    // atan2 of |a x b| and a.b: exactly 0 for equal normals, and accurate at small angles, where
    // acos of a rounded cosine is not.
    const double angle = std::atan2(na.cross(nb).norm(), na.dot(nb)) * 180 / M_PI;
    angle_sum += angle;
    r.max_normal_angle = std::max(r.max_normal_angle, angle);
    r.far_normal_pixels += angle > kFarNormalDegrees;
    ++r.normal_pixels;
  }
  const double mse = squared / double(3 * std::max<std::size_t>(r.pixels, 1));
  r.psnr = mse > 0 ? 10 * std::log10(1 / mse) : std::numeric_limits<double>::infinity();
  if (r.normal_pixels > 0) {
    r.mean_normal_angle = angle_sum / double(r.normal_pixels);
    r.far_normal_fraction = double(r.far_normal_pixels) / double(r.normal_pixels);
  }
  // When B covers nothing, any extra pixel is an unbounded fraction of its coverage: inf, which
  // fails every threshold.
  const double inf = std::numeric_limits<double>::infinity();
  r.hole_fraction = r.covered_b > 0 ? double(r.holes) / double(r.covered_b) : (r.holes ? inf : 0);
  r.extra_fraction =
      r.covered_b > 0 ? double(r.extras) / double(r.covered_b) : (r.extras ? inf : 0);
  return r;
}

}  // namespace quadrics::renderer
