#pragma once
#include <filesystem>
#include <string>

#include "reconstruct/point_cloud.hpp"

namespace quadrics {

struct CloudReadReport {
  std::size_t dropped_zero_normals = 0;  // see README: policy for zero-length normals
};

// Reads PLY (ascii / binary LE / binary BE), XYZ (3 or 6 columns) or OFF. Throws
// std::runtime_error naming the file and the problem (missing, truncated, malformed, NaN,
// empty, degenerate...).
PointCloud read_cloud(const std::filesystem::path& path, CloudReadReport* report = nullptr);
// In-memory variants used by the fuzzers and tests; `name` appears in error messages.
PointCloud parse_ply_cloud(std::string_view bytes, const std::string& name,
                           CloudReadReport* report = nullptr);
PointCloud parse_xyz_cloud(std::string_view text, const std::string& name,
                           CloudReadReport* report = nullptr);
// Binary little-endian PLY with float x y z [nx ny nz].
void write_ply_cloud(const std::filesystem::path& path, const PointCloud& cloud);

}  // namespace quadrics
