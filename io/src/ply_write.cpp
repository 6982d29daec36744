#include <algorithm>
#include <bit>
#include <cstring>
#include <string>
#include <vector>

#include "io/ply.hpp"
#include "util/atomic_file.hpp"
#include "util/error.hpp"

namespace quadrics::io::ply {
namespace {

static_assert(std::endian::native == std::endian::little,
              "write_binary_ply writes the host's float bytes as little endian");

}  // namespace

void write_binary_ply(const std::filesystem::path& path, std::span<const FloatColumn> columns,
                      std::size_t vertex_count,
                      std::span<const std::array<std::uint32_t, 3>> faces) {
  util::AtomicFile file(path);
  std::string header = "ply\nformat binary_little_endian 1.0\ncomment written by quadrics\n";
  header += "element vertex " + std::to_string(vertex_count) + "\n";
  for (const FloatColumn& c : columns) header += "property float " + std::string(c.name) + "\n";
  if (!faces.empty()) {
    header += "element face " + std::to_string(faces.size()) + "\n";
    header += "property list uchar int vertex_indices\n";
  }
  header += "end_header\n";
  file.write(header);

  // Interleave in blocks so memory stays small whatever the cloud size.
  const std::size_t stride = columns.size() * sizeof(float);
  constexpr std::size_t kBlock = 1 << 16;
  std::vector<char> buffer(kBlock * std::max<std::size_t>(stride, 13));
  for (std::size_t first = 0; first < vertex_count; first += kBlock) {
    const std::size_t n = std::min(kBlock, vertex_count - first);
    char* out = buffer.data();
    for (std::size_t i = first; i < first + n; ++i)
      for (const FloatColumn& c : columns) {
        std::memcpy(out, &c.values[i], sizeof(float));
        out += sizeof(float);
      }
    file.write(buffer.data(), n * stride);
  }
  for (std::size_t first = 0; first < faces.size(); first += kBlock) {
    const std::size_t n = std::min(kBlock, faces.size() - first);
    char* out = buffer.data();
    for (std::size_t f = first; f < first + n; ++f) {
      *out++ = 3;
      for (std::uint32_t v : faces[f]) {
        const std::int32_t index = static_cast<std::int32_t>(v);
        std::memcpy(out, &index, sizeof index);
        out += sizeof index;
      }
    }
    file.write(buffer.data(), n * 13);
  }
  file.commit();
}

}  // namespace quadrics::io::ply
