#pragma once
// Image files through OpenImageIO: the only code that links it, so that commands without images
// do not load its ~250 shared libraries (quadrics-render links this; quadrics does not).
#include <filesystem>

#include "renderer/framebuffer.hpp"

namespace quadrics::image_io {

// Format from the extension (.exr, .png, .jpg/.jpeg); `background` (linear RGB) shows through
// uncovered pixels of PNG and JPEG. Throws quadrics::Error naming the file.
void write_image(const std::filesystem::path& path, const renderer::Framebuffer& fb,
                 const Vec3& background);

// Any format OpenImageIO reads, as float channels. Throws quadrics::Error naming the file.
renderer::ImageFile read_image(const std::filesystem::path& path);

}  // namespace quadrics::image_io
