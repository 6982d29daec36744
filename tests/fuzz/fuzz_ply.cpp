// libFuzzer target: the PLY cloud reader and the PLY mesh reader (which exercises face lists).
// Only std::runtime_error is an expected outcome; anything else (another exception, a
// sanitizer report, an absurd allocation) is a bug.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string_view>

#include "io/cloud_io.hpp"
#include "io/triangle_mesh.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  try {
    quadrics::io::CloudReadReport report;
    (void)quadrics::io::parse_ply_cloud(bytes, "fuzz.ply", &report);
  } catch (const std::runtime_error&) {
  }
  try {
    (void)quadrics::io::parse_mesh(bytes, quadrics::io::MeshFormat::ply, "fuzz.ply");
  } catch (const std::runtime_error&) {
  }
  return 0;
}
