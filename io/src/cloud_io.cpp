#include "io/cloud_io.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <stdexcept>

#include "cloud_io_finalize.hpp"
#include "io/ply.hpp"
#include "util/atomic_file.hpp"
#include "util/error.hpp"
#include "util/text.hpp"

namespace quadrics::io {
namespace {

// Normals shorter than this are "zero-length": no direction can be trusted.
constexpr double kMinNormalLength = 1e-12;

void check_coordinates(const PointCloud& cloud, const std::string& name) {
  for (std::size_t i = 0; i < cloud.size(); ++i)
    if (!std::isfinite(cloud.x[i]) || !std::isfinite(cloud.y[i]) || !std::isfinite(cloud.z[i]))
      fail(name, "point " + std::to_string(i) + " has a coordinate " + util::kNotAFiniteFloat +
                     " (" + std::to_string(cloud.x[i]) + " " + std::to_string(cloud.y[i]) + " " +
                     std::to_string(cloud.z[i]) + ")");
}

// Normalizes in place and compacts away the zero-length ones; returns how many were dropped.
std::size_t normalize_normals(PointCloud& c, const std::string& name) {
  std::size_t kept = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const double nx = c.nx[i], ny = c.ny[i], nz = c.nz[i];
    if (!std::isfinite(nx) || !std::isfinite(ny) || !std::isfinite(nz))
      fail(name, "point " + std::to_string(i) + " has a normal " + util::kNotAFiniteFloat);
    const double length = std::sqrt(nx * nx + ny * ny + nz * nz);
    if (length < kMinNormalLength) continue;
    c.x[kept] = c.x[i], c.y[kept] = c.y[i], c.z[kept] = c.z[i];
    c.nx[kept] = static_cast<float>(nx / length);
    c.ny[kept] = static_cast<float>(ny / length);
    c.nz[kept] = static_cast<float>(nz / length);
    ++kept;
  }
  const std::size_t dropped = c.size() - kept;
  if (kept == 0) fail(name, "all " + std::to_string(dropped) + " normals are zero-length");
  for (std::vector<float>* v : {&c.x, &c.y, &c.z, &c.nx, &c.ny, &c.nz}) v->resize(kept);
  return dropped;
}

void check_not_degenerate(const PointCloud& c, const std::string& name) {
  const auto all_equal = [](const std::vector<float>& v) {
    return std::all_of(v.begin(), v.end(), [&](float a) { return a == v[0]; });
  };
  if (all_equal(c.x) && all_equal(c.y) && all_equal(c.z))
    fail(name, "all " + std::to_string(c.size()) +
                   " points are identical (a degenerate cloud has no surface)");
}

}  // namespace

namespace detail {

void finalize_cloud(PointCloud& cloud, const std::string& name, CloudReadReport* report) {
  if (cloud.empty()) fail(name, "empty cloud (no points)");
  check_coordinates(cloud, name);
  const std::size_t dropped = cloud.has_normals() ? normalize_normals(cloud, name) : 0;
  check_not_degenerate(cloud, name);
  if (report) report->dropped_zero_normals = dropped;
}

}  // namespace detail

PointCloud read_cloud(const std::filesystem::path& path, CloudReadReport* report) {
  const FileBytes file = read_file_bytes(path);
  const std::string name = path.string();
  const std::string_view bytes = file.view();
  const std::string ext = util::lower_extension(path);
  if (ext == ".ply") return parse_ply_cloud(bytes, name, report);
  if (ext == ".xyz" || ext == ".txt") return parse_xyz_cloud(bytes, name, report);
  if (ext == ".off") return parse_off_cloud(bytes, name, report);
  // Unknown extension: trust only unambiguous magic words.
  if (bytes.starts_with("ply\n") || bytes.starts_with("ply\r\n"))
    return parse_ply_cloud(bytes, name, report);
  std::size_t i = 0;
  while (i < bytes.size() && std::isspace(static_cast<unsigned char>(bytes[i]))) ++i;
  const std::string_view word = bytes.substr(i, bytes.substr(i).find_first_of(" \t\r\n"));
  if (word.ends_with("OFF") && word.size() <= 7) return parse_off_cloud(bytes, name, report);
  fail(name, "unknown point-cloud format (expected .ply, .xyz, .txt or .off)");
}

void write_ply_cloud(const std::filesystem::path& path, const PointCloud& cloud) {
  const std::size_t n = cloud.size();
  if (cloud.y.size() != n || cloud.z.size() != n ||
      (cloud.has_normals() &&
       (cloud.nx.size() != n || cloud.ny.size() != n || cloud.nz.size() != n)))
    fail(path.string(), "inconsistent cloud arrays");
  const ply::FloatColumn columns[] = {{"x", cloud.x.data()},   {"y", cloud.y.data()},
                                      {"z", cloud.z.data()},   {"nx", cloud.nx.data()},
                                      {"ny", cloud.ny.data()}, {"nz", cloud.nz.data()}};
  ply::write_binary_ply(path, std::span(columns, cloud.has_normals() ? 6 : 3), n);
}

void write_xyz_cloud(const std::filesystem::path& path, const PointCloud& cloud) {
  util::AtomicFile file(path);
  const bool normals = cloud.has_normals();
  std::string buffer;
  buffer.reserve(1 << 20);
  char number[32];
  const auto put = [&](float v, char separator) {
    const auto result = std::to_chars(number, number + sizeof number, v);
    buffer.append(number, result.ptr);
    buffer.push_back(separator);
  };
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    put(cloud.x[i], ' '), put(cloud.y[i], ' '), put(cloud.z[i], normals ? ' ' : '\n');
    if (normals) put(cloud.nx[i], ' '), put(cloud.ny[i], ' '), put(cloud.nz[i], '\n');
    if (buffer.size() > (1 << 20) - 128 || i + 1 == cloud.size()) {
      file.write(buffer);
      buffer.clear();
    }
  }
  file.commit();
}

void write_cloud(const std::filesystem::path& path, const PointCloud& cloud) {
  const std::string ext = util::lower_extension(path);
  if (ext == ".ply") return write_ply_cloud(path, cloud);
  if (ext == ".xyz" || ext == ".txt") return write_xyz_cloud(path, cloud);
  fail(path.string(), "unknown point-cloud output format (expected .ply, .xyz or .txt)");
}

}  // namespace quadrics::io
