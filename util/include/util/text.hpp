#pragma once
// Small conversions shared by the file readers and writers.
#include <cctype>
#include <cfloat>
#include <cmath>
#include <cstdio>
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

// Why `v` cannot be stored as a float, for messages: "nan is not finite", "1e+39 is beyond float
// range (magnitude at most 3.40282e+38)"; empty when it can. A finite value too large for a
// float is not called non-finite.
inline std::string float_range_problem(double v) {
  char text[96];
  if (!std::isfinite(v))
    std::snprintf(text, sizeof text, "%g is not finite", v);
  else if (std::abs(v) > static_cast<double>(FLT_MAX))
    std::snprintf(text, sizeof text, "%g is beyond float range (magnitude at most %g)", v,
                  static_cast<double>(FLT_MAX));
  else
    return {};
  return text;
}

// For values already stored as floats, where a double beyond float range became infinite.
inline constexpr const char* kNotAFiniteFloat = "infinite, NaN or beyond float range";

}  // namespace quadrics::util
