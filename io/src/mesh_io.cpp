// read_mesh / write_mesh: OFF (hand-written, line based), PLY (quadric_core/ply.hpp) and OBJ
// (tinyobjloader). Every reader ends in validate(): finite coordinates, indices in range.
#include <tiny_obj_loader.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cfloat>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>

#include "io/ply.hpp"
#include "io/triangle_mesh.hpp"
#include "util/atomic_file.hpp"
#include "util/error.hpp"
#include "util/text.hpp"

namespace quadrics::io {
namespace {

// Appends the fan triangulation of one polygon after checking its indices.
void add_polygon(TriangleMesh& mesh, const std::int64_t* indices, std::size_t n, std::size_t face,
                 const std::string& name) {
  if (n < 3)
    fail(name, "face " + std::to_string(face) + " has " + std::to_string(n) +
                   " vertices (at least 3 needed)");
  const std::int64_t vertex_count = static_cast<std::int64_t>(mesh.vertices.size());
  for (std::size_t k = 0; k < n; ++k)
    if (indices[k] < 0 || indices[k] >= vertex_count)
      fail(name, "face " + std::to_string(face) + ": vertex index " + std::to_string(indices[k]) +
                     " out of range (" + std::to_string(vertex_count) + " vertices)");
  for (std::size_t k = 1; k + 1 < n; ++k)
    mesh.triangles.push_back({static_cast<std::uint32_t>(indices[0]),
                              static_cast<std::uint32_t>(indices[k]),
                              static_cast<std::uint32_t>(indices[k + 1])});
}

void validate(const TriangleMesh& mesh, const std::string& name) {
  if (mesh.vertices.empty()) fail(name, "mesh has no vertices");
  if (mesh.vertices.size() > std::numeric_limits<std::uint32_t>::max())
    fail(name, "too many vertices for 32-bit indices");
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
    for (float c : mesh.vertices[i])
      if (!std::isfinite(c))
        fail(name, "vertex " + std::to_string(i) + " has a coordinate " + util::kNotAFiniteFloat);
  for (std::size_t i = 0; i < mesh.normals.size(); ++i)
    for (float c : mesh.normals[i])
      if (!std::isfinite(c))
        fail(name, "vertex " + std::to_string(i) + " has a normal " + util::kNotAFiniteFloat);
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
    for (std::uint32_t v : mesh.triangles[t])
      if (v >= mesh.vertices.size())
        fail(name, "triangle " + std::to_string(t) + ": vertex index out of range");
}

// ---- OFF ------------------------------------------------------------------------------------

// Non-blank lines with '#' comments removed, numbered for messages.
class OffLines {
 public:
  explicit OffLines(std::string_view text) : text_(text) {}
  bool next(std::string_view& line) {
    while (pos_ < text_.size()) {
      std::size_t eol = text_.find('\n', pos_);
      if (eol == std::string_view::npos) eol = text_.size();
      line = text_.substr(pos_, eol - pos_);
      pos_ = eol + 1;
      ++number_;
      if (const std::size_t hash = line.find('#'); hash != std::string_view::npos)
        line = line.substr(0, hash);
      if (std::any_of(line.begin(), line.end(),
                      [](char c) { return !std::isspace(static_cast<unsigned char>(c)); }))
        return true;
    }
    return false;
  }
  std::size_t number() const { return number_; }

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  std::size_t number_ = 0;
};

std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> words;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    const std::size_t start = i;
    while (i < line.size() && !std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    if (i > start) words.push_back(line.substr(start, i - start));
  }
  return words;
}

template <class T>
bool parse_number(std::string_view token, T& value) {
  const char* first = token.data();
  const char* last = first + token.size();
  if (first != last && *first == '+') ++first;
  const auto [end, ec] = std::from_chars(first, last, value);
  return ec == std::errc{} && end == last;
}

struct OffKeyword {
  bool normals = false;
  bool colors = false;
  bool texture = false;
};

// [ST][C][N]OFF; 4D and binary OFF are refused.
OffKeyword parse_off_keyword(std::string_view word, const std::string& name) {
  OffKeyword keyword;
  if (word.size() < 3 || word.substr(word.size() - 3) != "OFF")
    fail(name, "not an OFF file (first word '" + std::string(word.substr(0, 20)) + "')");
  std::string_view prefix = word.substr(0, word.size() - 3);
  if (prefix.starts_with("ST")) keyword.texture = true, prefix.remove_prefix(2);
  if (prefix.starts_with("C")) keyword.colors = true, prefix.remove_prefix(1);
  if (prefix.starts_with("N")) keyword.normals = true, prefix.remove_prefix(1);
  if (!prefix.empty()) fail(name, "unsupported OFF variant '" + std::string(word) + "'");
  return keyword;
}

TriangleMesh parse_off(std::string_view text, const std::string& name) {
  OffLines lines(text);
  std::string_view line;
  const auto at = [&](const std::string& what) {
    fail(name, "line " + std::to_string(lines.number()) + ": " + what);
  };
  if (!lines.next(line)) fail(name, "empty file (no OFF header)");
  std::vector<std::string_view> words = split(line);
  const OffKeyword keyword = parse_off_keyword(words[0], name);
  words.erase(words.begin());
  if (words.empty()) {
    if (!lines.next(line)) fail(name, "missing OFF counts line");
    words = split(line);
  }
  if (words.size() == 1 && words[0] == "BINARY") fail(name, "binary OFF is not supported");
  std::uint64_t nv = 0, nf = 0, ne = 0;
  if (words.size() < 2 || words.size() > 3 || !parse_number(words[0], nv) ||
      !parse_number(words[1], nf) || (words.size() == 3 && !parse_number(words[2], ne)))
    at("expected 'vertices faces [edges]' counts");

  TriangleMesh mesh;
  // Each vertex line holds at least 6 characters ("0 0 0\n"): reserve no more than that.
  mesh.vertices.reserve(std::min<std::uint64_t>(nv, text.size() / 6 + 1));
  if (keyword.normals) mesh.normals.reserve(mesh.vertices.capacity());
  const std::size_t values = 3 + (keyword.normals ? 3 : 0);
  const bool extras_allowed = keyword.colors || keyword.texture;
  for (std::uint64_t i = 0; i < nv; ++i) {
    if (!lines.next(line))
      fail(name, "truncated: vertex " + std::to_string(i) + " of " + std::to_string(nv));
    words = split(line);
    if (words.size() < values || (!extras_allowed && words.size() != values))
      at("vertex " + std::to_string(i) + " of " + std::to_string(nv) + ": expected " +
         std::to_string(values) + " values, found " + std::to_string(words.size()));
    std::array<double, 6> v{};
    for (std::size_t k = 0; k < values; ++k)
      if (!parse_number(words[k], v[k]))
        at("vertex " + std::to_string(i) + ": bad number '" + std::string(words[k].substr(0, 40)) +
           "'");
    for (std::size_t k = 0; k < values; ++k)
      if (const std::string why = util::float_range_problem(v[k]); !why.empty())
        at("vertex " + std::to_string(i) + ": " + (k < 3 ? "coordinate " : "normal component ") +
           why);
    mesh.vertices.push_back(
        {util::narrow_to_float(v[0]), util::narrow_to_float(v[1]), util::narrow_to_float(v[2])});
    if (keyword.normals)
      mesh.normals.push_back(
          {util::narrow_to_float(v[3]), util::narrow_to_float(v[4]), util::narrow_to_float(v[5])});
  }
  mesh.triangles.reserve(std::min<std::uint64_t>(nf, text.size() / 8 + 1));
  std::vector<std::int64_t> indices;
  for (std::uint64_t f = 0; f < nf; ++f) {
    if (!lines.next(line))
      fail(name, "truncated: face " + std::to_string(f) + " of " + std::to_string(nf));
    words = split(line);
    std::uint64_t n = 0;
    if (!parse_number(words[0], n))
      at("face " + std::to_string(f) + ": bad vertex count '" +
         std::string(words[0].substr(0, 40)) + "'");
    if (n >= words.size())  // extra words after the indices are colors
      at("face " + std::to_string(f) + ": expected " + std::to_string(n) + " indices, found " +
         std::to_string(words.size() - 1));
    indices.resize(n);
    for (std::size_t k = 0; k < n; ++k)
      if (!parse_number(words[k + 1], indices[k]))
        at("face " + std::to_string(f) + ": bad index '" + std::string(words[k + 1].substr(0, 40)) +
           "'");
    add_polygon(mesh, indices.data(), n, f, name);
  }
  if (lines.next(line)) at("unexpected data after the last face (counts in the header too small?)");
  return mesh;
}

// ---- PLY ------------------------------------------------------------------------------------

TriangleMesh parse_ply_mesh(std::string_view bytes, const std::string& name) {
  const ply::Header header = ply::parse_ply_header(bytes, name);
  const ply::ElementRequest requests[] = {
      {"vertex",
       {{"x"}, {"y"}, {"z"}, {"nx", "normal_x"}, {"ny", "normal_y"}, {"nz", "normal_z"}},
       {}},
      {"face", {}, {"vertex_indices", "vertex_index"}},
  };
  const std::vector<ply::ElementData> data = ply::read_ply(bytes, header, requests, name);
  const ply::ElementData& vertex = data[0];
  if (!vertex.present) fail(name, "no 'vertex' element");
  static constexpr const char* kAxes[] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a)
    if (!vertex.has_scalar[a])
      fail(name, std::string("no '") + kAxes[a] + "' property in element 'vertex'");
  TriangleMesh mesh;
  const std::size_t n = vertex.scalars[0].size();
  mesh.vertices.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    mesh.vertices[i] = {vertex.scalars[0][i], vertex.scalars[1][i], vertex.scalars[2][i]};
  if (vertex.has_scalar[3] && vertex.has_scalar[4] && vertex.has_scalar[5]) {
    mesh.normals.resize(n);
    for (std::size_t i = 0; i < n; ++i)
      mesh.normals[i] = {vertex.scalars[3][i], vertex.scalars[4][i], vertex.scalars[5][i]};
  }
  const ply::ElementData& face = data[1];
  if (face.present && face.count > 0 && !face.has_list)
    fail(name, "element 'face' has no 'vertex_indices' list");
  if (face.has_list) {
    mesh.triangles.reserve(face.list_values.size() / 3);
    for (std::size_t f = 0; f + 1 < face.list_offsets.size(); ++f) {
      const std::uint64_t first = face.list_offsets[f];
      add_polygon(mesh, face.list_values.data() + first, face.list_offsets[f + 1] - first, f, name);
    }
  }
  return mesh;
}

// ---- OBJ ------------------------------------------------------------------------------------

TriangleMesh parse_obj(std::string_view text, const std::string& name) {
  tinyobj::ObjReaderConfig config;
  config.triangulate = true;
  config.vertex_color = false;
  tinyobj::ObjReader reader;
  if (!reader.ParseFromString(std::string(text), std::string(), config)) {
    std::string error = reader.Error();
    while (!error.empty() && error.back() == '\n') error.pop_back();
    fail(name, "OBJ: " + (error.empty() ? std::string("parse error") : error));
  }
  const tinyobj::attrib_t& attrib = reader.GetAttrib();
  TriangleMesh mesh;
  const std::size_t nv = attrib.vertices.size() / 3;
  mesh.vertices.resize(nv);
  for (std::size_t i = 0; i < nv; ++i)
    for (int a = 0; a < 3; ++a)
      mesh.vertices[i][a] = util::narrow_to_float(attrib.vertices[3 * i + a]);
  // OBJ indexes normals per corner; a vertex takes the normal of its first corner that has one.
  const std::size_t nn = attrib.normals.size() / 3;
  std::vector<std::array<float, 3>> normals(nn > 0 ? nv : 0, {0, 0, 0});
  std::vector<bool> has_normal(normals.size(), false);
  std::size_t face = 0;
  for (const tinyobj::shape_t& shape : reader.GetShapes()) {
    const std::vector<tinyobj::index_t>& corners = shape.mesh.indices;
    std::size_t offset = 0;
    for (const unsigned char n : shape.mesh.num_face_vertices) {
      if (offset + n > corners.size()) fail(name, "OBJ: inconsistent face list");
      std::int64_t indices[3];
      if (n != 3) fail(name, "OBJ: face " + std::to_string(face) + " was not triangulated");
      for (std::size_t k = 0; k < 3; ++k) {
        const tinyobj::index_t& c = corners[offset + k];
        indices[k] = c.vertex_index;
        const bool in_range = c.vertex_index >= 0 && static_cast<std::size_t>(c.vertex_index) < nv;
        if (in_range && c.normal_index >= 0 && static_cast<std::size_t>(c.normal_index) < nn &&
            !has_normal[static_cast<std::size_t>(c.vertex_index)]) {
          const std::size_t v = static_cast<std::size_t>(c.vertex_index);
          const std::size_t m = static_cast<std::size_t>(c.normal_index);
          normals[v] = {util::narrow_to_float(attrib.normals[3 * m]),
                        util::narrow_to_float(attrib.normals[3 * m + 1]),
                        util::narrow_to_float(attrib.normals[3 * m + 2])};
          has_normal[v] = true;
        }
      }
      add_polygon(mesh, indices, 3, face++, name);
      offset += n;
    }
  }
  if (!normals.empty() &&
      std::all_of(has_normal.begin(), has_normal.end(), [](bool b) { return b; }))
    mesh.normals = std::move(normals);
  return mesh;
}

// ---- format choice --------------------------------------------------------------------------

std::optional<MeshFormat> sniff(std::string_view bytes) {
  std::size_t i = 0;
  while (i < bytes.size() && std::isspace(static_cast<unsigned char>(bytes[i]))) ++i;
  const std::string_view start = bytes.substr(i, 16);
  if (bytes.starts_with("ply\n") || bytes.starts_with("ply\r\n")) return MeshFormat::ply;
  const std::size_t word_end = start.find_first_of(" \t\r\n");
  const std::string_view word = start.substr(0, word_end);
  if (word.ends_with("OFF")) return MeshFormat::off;
  if (word == "v" || word == "#" || word == "o" || word == "g" || word == "mtllib")
    return MeshFormat::obj;
  return std::nullopt;
}

// ---- writers --------------------------------------------------------------------------------

void write_off(const std::filesystem::path& path, const TriangleMesh& mesh) {
  util::AtomicFile file(path);
  const bool normals = !mesh.normals.empty();
  std::fprintf(file.stream(), "%s\n%zu %zu 0\n", normals ? "NOFF" : "OFF", mesh.vertices.size(),
               mesh.triangles.size());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const auto& v = mesh.vertices[i];
    std::fprintf(file.stream(), "%.9g %.9g %.9g", v[0], v[1], v[2]);
    if (normals)
      std::fprintf(file.stream(), " %.9g %.9g %.9g", mesh.normals[i][0], mesh.normals[i][1],
                   mesh.normals[i][2]);
    std::fputc('\n', file.stream());
  }
  for (const auto& t : mesh.triangles)
    std::fprintf(file.stream(), "3 %u %u %u\n", t[0], t[1], t[2]);
  file.commit();
}

void write_obj(const std::filesystem::path& path, const TriangleMesh& mesh) {
  util::AtomicFile file(path);
  const bool normals = !mesh.normals.empty();
  for (const auto& v : mesh.vertices)
    std::fprintf(file.stream(), "v %.9g %.9g %.9g\n", v[0], v[1], v[2]);
  for (const auto& n : mesh.normals)
    std::fprintf(file.stream(), "vn %.9g %.9g %.9g\n", n[0], n[1], n[2]);
  for (const auto& t : mesh.triangles) {
    if (normals)
      std::fprintf(file.stream(), "f %u//%u %u//%u %u//%u\n", t[0] + 1, t[0] + 1, t[1] + 1,
                   t[1] + 1, t[2] + 1, t[2] + 1);
    else
      std::fprintf(file.stream(), "f %u %u %u\n", t[0] + 1, t[1] + 1, t[2] + 1);
  }
  file.commit();
}

void write_ply_mesh(const std::filesystem::path& path, const TriangleMesh& mesh) {
  const std::size_t n = mesh.vertices.size();
  std::vector<float> columns[6];
  const bool normals = !mesh.normals.empty();
  for (int a = 0; a < (normals ? 6 : 3); ++a) {
    columns[a].resize(n);
    for (std::size_t i = 0; i < n; ++i)
      columns[a][i] = a < 3 ? mesh.vertices[i][a] : mesh.normals[i][a - 3];
  }
  const ply::FloatColumn all[] = {{"x", columns[0].data()},  {"y", columns[1].data()},
                                  {"z", columns[2].data()},  {"nx", columns[3].data()},
                                  {"ny", columns[4].data()}, {"nz", columns[5].data()}};
  ply::write_binary_ply(path, std::span(all, normals ? 6 : 3), n, mesh.triangles);
}

}  // namespace

TriangleMesh parse_mesh(std::string_view bytes, MeshFormat format, const std::string& name) {
  TriangleMesh mesh;
  switch (format) {
    case MeshFormat::off:
      mesh = parse_off(bytes, name);
      break;
    case MeshFormat::ply:
      mesh = parse_ply_mesh(bytes, name);
      break;
    case MeshFormat::obj:
      mesh = parse_obj(bytes, name);
      break;
  }
  validate(mesh, name);
  return mesh;
}

TriangleMesh read_mesh(const std::filesystem::path& path) {
  const FileBytes bytes = read_file_bytes(path);
  const std::string ext = util::lower_extension(path);
  std::optional<MeshFormat> format;
  if (ext == ".off")
    format = MeshFormat::off;
  else if (ext == ".ply")
    format = MeshFormat::ply;
  else if (ext == ".obj")
    format = MeshFormat::obj;
  else
    format = sniff(bytes.view());
  if (!format) quadrics::fail(path.string(), "unknown mesh format (expected .off, .ply or .obj)");
  return parse_mesh(bytes.view(), *format, path.string());
}

void write_mesh(const std::filesystem::path& path, const TriangleMesh& mesh) {
  if (!mesh.normals.empty() && mesh.normals.size() != mesh.vertices.size())
    quadrics::fail(path.string(), "mesh has " + std::to_string(mesh.normals.size()) +
                                      " normals for " + std::to_string(mesh.vertices.size()) +
                                      " vertices");
  const std::string ext = util::lower_extension(path);
  if (ext == ".off") return write_off(path, mesh);
  if (ext == ".ply") return write_ply_mesh(path, mesh);
  if (ext == ".obj") return write_obj(path, mesh);
  quadrics::fail(path.string(), "unknown mesh format (expected .off, .ply or .obj)");
}

}  // namespace quadrics::io
