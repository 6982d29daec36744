// libFuzzer target: the scene JSON parser (renderer/src/scene_parser.cpp). Files the scene names
// are resolved against a directory that holds none, so each is refused where it is read. Only
// std::runtime_error (quadrics::Error; the parser turns nlohmann's parse errors into one) is an
// expected outcome: any other nlohmann exception escaping (a type or range error) is a bug.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string_view>

#include "renderer/scene_desc.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    (void)quadrics::renderer::parse_scene(text, "fuzz.json", "/nonexistent-fuzz-dir");
  } catch (const std::runtime_error&) {
  }
  return 0;
}
