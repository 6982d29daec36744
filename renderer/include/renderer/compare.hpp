#pragma once
// Comparing two renders of the same view (`quadrics compare A B`): B is the reference.
#include "renderer/framebuffer.hpp"

namespace quadrics::renderer {

inline constexpr double kFarNormalDegrees = 10;

// What compare_images measures; the CLI checks the thresholds on it.
struct CompareResult {
  std::size_t pixels = 0;
  std::size_t covered_a = 0, covered_b = 0;            // alpha >= 0.5
  std::size_t holes = 0;                               // covered in B, not in A
  std::size_t extras = 0;                              // covered in A, not in B
  double hole_fraction = 0, extra_fraction = 0;        // of B's covered pixels
  bool has_coverage = false;                           // both have alpha
  bool has_normals = false;                            // both have N.x N.y N.z
  std::size_t normal_pixels = 0;                       // covered in both, with a normal in both
  double mean_normal_angle = 0, max_normal_angle = 0;  // degrees
  // Of normal_pixels, those whose angle exceeds kFarNormalDegrees (a crease rounded off, a lip).
  std::size_t far_normal_pixels = 0;
  double far_normal_fraction = 0;
  double psnr = 0;  // dB over R, G, B clamped to [0, 1]; +inf when identical
  // The colour space PSNR is measured in: sRGB-encoded colour over the background when either
  // image is a PNG/JPEG (an EXR is converted to it), else the EXRs' linear colour.
  bool display_colours = false;
};

// Throws quadrics::Error if the sizes differ.
CompareResult compare_images(const ImageFile& a, const ImageFile& b);

}  // namespace quadrics::renderer
