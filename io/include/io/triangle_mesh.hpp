#pragma once
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace quadrics::io {

struct TriangleMesh {
  std::vector<std::array<float, 3>> vertices;
  std::vector<std::array<std::uint32_t, 3>> triangles;
  std::vector<std::array<float, 3>> normals;  // per vertex; empty when absent
};

// Reads a triangle mesh from OFF, PLY or OBJ (by extension, then by content). Polygons are
// fan-triangulated. Throws std::runtime_error naming the file and the problem.
TriangleMesh read_mesh(const std::filesystem::path& path);
// In-memory variant (tests, fuzzers, the point-cloud reader); `name` prefixes error messages.
// Validates counts, indices (in range) and coordinates (finite). Faces may be absent.
enum class MeshFormat { off, ply, obj };
TriangleMesh parse_mesh(std::string_view bytes, MeshFormat format, const std::string& name);
// Writes OFF, PLY (binary) or OBJ by extension; vertex normals when present.
void write_mesh(const std::filesystem::path& path, const TriangleMesh& mesh);

}  // namespace quadrics::io
