// libFuzzer target: the OFF readers, as a mesh (mesh_io.cpp) and as a cloud (cloud_io_off.cpp:
// area-weighted vertex normals from the faces). Only std::runtime_error is an expected outcome.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string_view>

#include "io/cloud_io.hpp"
#include "io/triangle_mesh.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    (void)quadrics::io::parse_mesh(text, quadrics::io::MeshFormat::off, "fuzz.off");
  } catch (const std::runtime_error&) {
  }
  try {
    quadrics::io::CloudReadReport report;
    (void)quadrics::io::parse_off_cloud(text, "fuzz.off", &report);
  } catch (const std::runtime_error&) {
  }
  return 0;
}
