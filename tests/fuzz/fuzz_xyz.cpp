// libFuzzer target: the text cloud readers, XYZ and OFF (the OFF parser is shared with the
// mesh reader). Only std::runtime_error is an expected outcome.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string_view>

#include "io/cloud_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    quadrics::io::CloudReadReport report;
    (void)quadrics::io::parse_xyz_cloud(text, "fuzz.xyz", &report);
  } catch (const std::runtime_error&) {
  }
  try {
    (void)quadrics::io::parse_off_cloud(text, "fuzz.off");
  } catch (const std::runtime_error&) {
  }
  return 0;
}
