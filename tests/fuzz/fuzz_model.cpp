// libFuzzer target for the .qsm loader: any input either parses into a valid model or throws
// std::runtime_error; nothing else (crash, sanitizer report, other exception, huge allocation).
// The checksum is not verified here, so mutations reach the field validation.
#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>

#include "quadric_core/intersect.hpp"
#include "quadric_core/model.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::byte> bytes(reinterpret_cast<const std::byte*>(data), size);
  try {
    const quadrics::core::Model model = quadrics::core::parse_model(bytes, "fuzz.qsm", false);
    // A model that loads must be safe to use: cut it and trace a ray through every cell.
    const quadrics::Ray ray{{0.5, 0.5, -1}, {0.01, 0.02, 1}};
    for (const auto& cell : model.cells(model.options.error))
      (void)quadrics::core::intersect_ray(cell.surface, ray, 0, 1e30);
    for (const auto& cell : model.cells())
      (void)quadrics::core::intersect_ray(cell.surface, ray, 0, 1e30);
    // Re-saving a loaded model must succeed (save validates with the same rules).
    (void)quadrics::core::serialize_model(model, "fuzz.qsm");
  } catch (const std::runtime_error&) {
  }
  return 0;
}
