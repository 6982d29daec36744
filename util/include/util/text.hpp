#pragma once
// Small conversions shared by the file readers and writers.
#include <cctype>
#include <cfloat>
#include <filesystem>
#include <limits>
#include <string>

namespace quadrics::util {

// The file's extension with its dot, lower case ("x.PLY" -> ".ply"), to choose a format.
inline std::string lower_extension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

// double -> float without undefined behaviour beyond float's range: +-inf there, NaN stays NaN.
inline float narrow_to_float(double v) {
  if (v > static_cast<double>(FLT_MAX)) return std::numeric_limits<float>::infinity();
  if (v < -static_cast<double>(FLT_MAX)) return -std::numeric_limits<float>::infinity();
  return static_cast<float>(v);
}

}  // namespace quadrics::util
