#pragma once
// The render's output buffers (AOVs) and their files. EXR holds every AOV as named float
// channels: R G B (linear, premultiplied by coverage) A (coverage), N.x N.y N.z (world-space
// unit normal facing the camera, 0 where nothing was hit), Z (camera distance, +inf where
// nothing was hit), cell (leaf index of the quadric hit, -1 otherwise), kind (0 none or not a
// quadric, 1 bivariate, 2 general). PNG and JPEG hold the color composited over the
// background, sRGB encoded, 8 bits.
#include <filesystem>
#include <vector>

#include "renderer/scene_desc.hpp"

namespace quadrics::renderer {

struct Framebuffer {
  int width = 0, height = 0;
  std::vector<float> rgb;     // 3 per pixel
  std::vector<float> alpha;   // 1 per pixel
  std::vector<float> normal;  // 3 per pixel
  std::vector<float> depth, cell, kind;

  Framebuffer() = default;
  Framebuffer(int w, int h);  // every pixel empty (set_empty)
  std::size_t pixels() const { return std::size_t(width) * std::size_t(height); }
  // Pixel i as nothing covers it: no colour or coverage, normal 0, depth infinite, cell -1,
  // kind 0.
  void set_empty(std::size_t i);
};

// Throws quadrics::Error unless the extension names a supported image format (.png, .jpg,
// .jpeg, .exr), so a typo is caught before rendering.
void check_image_path(const std::filesystem::path& path);

// An image file as read back: the channels it has (by name; PNG/JPEG give RGB, maybe A).
struct ImageFile {
  Framebuffer fb;
  bool has_alpha = false;
  bool has_normal = false;
  bool has_aovs = false;  // Z, cell, kind
  // Colour as PNG and JPEG hold it: composited over the background and sRGB encoded. False for
  // EXR (float channels): linear, premultiplied by coverage, to be composited over `background`
  // (the render's, from the file's metadata, else the scene default).
  bool display_encoded = false;
  Vec3 background = ImageDesc{}.background;
};
// sRGB transfer function (IEC 61966-2-1), linear -> encoded, both in [0, 1].
float srgb_encode(float linear);

}  // namespace quadrics::renderer
