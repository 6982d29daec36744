#pragma once
#include <filesystem>
#include <string>
#include <string_view>

#include "io/point_cloud.hpp"

namespace quadrics::io {

// Policy for zero-length normals: such points are dropped (their count is reported here, and
// callers should warn about it); a cloud whose normals are all zero-length is refused.
// Non-zero normals are normalized to unit length. Coordinates must be finite (else refused).
struct CloudReadReport {
  std::size_t dropped_zero_normals = 0;  // see README: policy for zero-length normals
};

// Reads PLY (ascii / binary LE / binary BE), XYZ (3 or 6 columns) or OFF, chosen by extension
// (.ply, .xyz/.txt, .off), else by content. Throws std::runtime_error naming the file and the
// problem (missing, truncated, malformed, NaN, empty, degenerate...).
PointCloud read_cloud(const std::filesystem::path& path, CloudReadReport* report = nullptr);
// In-memory variants used by the fuzzers and tests; `name` appears in error messages.
PointCloud parse_ply_cloud(std::string_view bytes, const std::string& name,
                           CloudReadReport* report = nullptr);
PointCloud parse_xyz_cloud(std::string_view text, const std::string& name,
                           CloudReadReport* report = nullptr);
// OFF: the vertices; with faces, area-weighted vertex normals from the faces (vertices in no
// face then have zero normals and are dropped); NOFF normals are used when there are no faces.
PointCloud parse_off_cloud(std::string_view text, const std::string& name,
                           CloudReadReport* report = nullptr);
// Binary little-endian PLY with float x y z [nx ny nz].
void write_ply_cloud(const std::filesystem::path& path, const PointCloud& cloud);
// Text "x y z [nx ny nz]" per line, shortest round-trip float formatting.
void write_xyz_cloud(const std::filesystem::path& path, const PointCloud& cloud);
// By extension: .ply (binary PLY) or .xyz/.txt.
void write_cloud(const std::filesystem::path& path, const PointCloud& cloud);

}  // namespace quadrics::io
