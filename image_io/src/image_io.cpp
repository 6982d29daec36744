// Framebuffers to image files and back through OpenImageIO (framebuffer.hpp lists the channels
// of each format). Every failure names the file, with OpenImageIO's own explanation.
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "image_io/image_io.hpp"
#include "util/atomic_file.hpp"
#include "util/error.hpp"
#include "util/text.hpp"

namespace quadrics::image_io {
namespace {

// Encodes in memory (OpenImageIO's vector proxy), then writes the bytes through the one atomic
// writer: a full disk fails there, checked, and never leaves a truncated image behind. The format
// follows the path's extension.
void encode_and_write(const std::filesystem::path& path, const OIIO::ImageSpec& spec,
                      OIIO::TypeDesc type, const void* pixels) {
  OIIO::Filesystem::IOVecOutput memory;
  auto out = OIIO::ImageOutput::create(path.string(), &memory);
  if (!out) fail(path.string(), "cannot write image: " + OIIO::geterror());
  if (!out->supports("ioproxy"))
    fail(path.string(),
         std::string("cannot write image: ") + out->format_name() + " cannot be encoded in memory");
  if (!out->open(path.string(), spec) || !out->write_image(type, pixels) || !out->close())
    fail(path.string(), out->geterror());
  const std::vector<unsigned char>& bytes = memory.buffer();
  util::write_file_atomically(
      path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

// Every AOV as one float channel, interleaved per pixel as OpenImageIO takes it; zip is lossless,
// so `compare` reads back exactly what was rendered. alpha_channel and z_channel tell readers
// which channels are coverage and depth.
// The background goes into the header (kBackgroundAttribute), so `compare` can composite the
// EXR's colour over it like the PNG of the same render.
constexpr const char* kBackgroundAttribute = "quadrics:background";

void write_exr(const std::filesystem::path& path, const renderer::Framebuffer& fb,
               const Vec3& background) {
  constexpr int kChannels = 10;
  OIIO::ImageSpec spec(fb.width, fb.height, kChannels, OIIO::TypeDesc::FLOAT);
  spec.channelnames = {"R", "G", "B", "A", "N.x", "N.y", "N.z", "Z", "cell", "kind"};
  spec.alpha_channel = 3;
  spec.z_channel = 7;
  spec.attribute("compression", "zip");
  const float bg[3] = {float(background[0]), float(background[1]), float(background[2])};
  spec.attribute(kBackgroundAttribute, OIIO::TypeDesc(OIIO::TypeDesc::FLOAT, 3), bg);
  std::vector<float> data(fb.pixels() * kChannels);
  for (std::size_t i = 0; i < fb.pixels(); ++i) {
    float* d = &data[i * kChannels];
    d[0] = fb.rgb[3 * i], d[1] = fb.rgb[3 * i + 1], d[2] = fb.rgb[3 * i + 2], d[3] = fb.alpha[i];
    d[4] = fb.normal[3 * i], d[5] = fb.normal[3 * i + 1], d[6] = fb.normal[3 * i + 2];
    d[7] = fb.depth[i], d[8] = fb.cell[i], d[9] = fb.kind[i];
  }
  encode_and_write(path, spec, OIIO::TypeDesc::FLOAT, data.data());
}

// The color over the background (the framebuffer's color is premultiplied by coverage:
// rgb + (1 - alpha) background), then sRGB encoded and rounded to 8 bits.
void write_8bit(const std::filesystem::path& path, const renderer::Framebuffer& fb,
                const Vec3& background, bool jpeg) {
  OIIO::ImageSpec spec(fb.width, fb.height, 3, OIIO::TypeDesc::UINT8);
  spec.attribute("oiio:ColorSpace", "sRGB");
  if (jpeg) spec.attribute("CompressionQuality", 95);
  std::vector<unsigned char> data(fb.pixels() * 3);
  for (std::size_t i = 0; i < fb.pixels(); ++i)
    for (int c = 0; c < 3; ++c) {
      const float over = fb.rgb[3 * i + std::size_t(c)] + (1 - fb.alpha[i]) * float(background[c]);
      data[3 * i + std::size_t(c)] =
          static_cast<unsigned char>(std::lround(255 * renderer::srgb_encode(over)));
    }
  encode_and_write(path, spec, OIIO::TypeDesc::UINT8, data.data());
}

}  // namespace

void write_image(const std::filesystem::path& path, const renderer::Framebuffer& fb,
                 const Vec3& background) {
  renderer::check_image_path(path);
  const std::string ext = util::lower_extension(path);
  if (ext == ".exr") return write_exr(path, fb, background);
  if (ext == ".png") return write_8bit(path, fb, background, false);
  if (ext == ".jpg" || ext == ".jpeg") return write_8bit(path, fb, background, true);
  fail(path.string(), "unknown image format '" + ext + "' (expected .png, .jpg or .exr)");
}

// Channels are found by name, so an EXR from elsewhere works if it has R, G, B; a missing alpha
// reads as fully covered, missing normals or AOVs keep the framebuffer's defaults and are flagged.
renderer::ImageFile read_image(const std::filesystem::path& path) {
  auto in = OIIO::ImageInput::open(path.string());
  if (!in) fail(path.string(), "cannot read image: " + OIIO::geterror());
  const OIIO::ImageSpec spec = in->spec();
  const int nch = spec.nchannels;
  std::vector<float> data(std::size_t(spec.width) * std::size_t(spec.height) * std::size_t(nch));
  if (!in->read_image(0, 0, 0, nch, OIIO::TypeDesc::FLOAT, data.data()))
    fail(path.string(), in->geterror());
  in->close();
  auto channel = [&](const std::string& name) {
    for (int c = 0; c < nch; ++c)
      if (spec.channelnames[std::size_t(c)] == name) return c;
    return -1;
  };
  renderer::ImageFile f;
  f.fb = renderer::Framebuffer(spec.width, spec.height);
  const int r = channel("R"), g = channel("G"), b = channel("B"), a = channel("A");
  const int nx = channel("N.x"), ny = channel("N.y"), nz = channel("N.z");
  const int z = channel("Z"), cell = channel("cell"), kind = channel("kind");
  if (r < 0 || g < 0 || b < 0) fail(path.string(), "no R, G, B channels");
  f.has_alpha = a >= 0;
  f.has_normal = nx >= 0 && ny >= 0 && nz >= 0;
  f.has_aovs = z >= 0 && cell >= 0 && kind >= 0;
  // Integer formats (PNG, JPEG) hold display colour; float ones (EXR) linear colour.
  f.display_encoded = !spec.format.is_floating_point();
  float bg[3];
  if (spec.getattribute(kBackgroundAttribute, OIIO::TypeDesc(OIIO::TypeDesc::FLOAT, 3), bg))
    f.background = Vec3(bg[0], bg[1], bg[2]);
  for (std::size_t i = 0; i < f.fb.pixels(); ++i) {
    const float* p = &data[i * std::size_t(nch)];
    f.fb.rgb[3 * i] = p[r], f.fb.rgb[3 * i + 1] = p[g], f.fb.rgb[3 * i + 2] = p[b];
    f.fb.alpha[i] = f.has_alpha ? p[a] : 1.f;
    if (f.has_normal)
      f.fb.normal[3 * i] = p[nx], f.fb.normal[3 * i + 1] = p[ny], f.fb.normal[3 * i + 2] = p[nz];
    if (f.has_aovs) f.fb.depth[i] = p[z], f.fb.cell[i] = p[cell], f.fb.kind[i] = p[kind];
  }
  return f;
}

}  // namespace quadrics::image_io
