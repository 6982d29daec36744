#include "mesh/sampler.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "io/ply.hpp"
#include "util/error.hpp"
#include "util/text.hpp"

namespace quadrics::mesh {
namespace {

// SplitMix64's output function: a counter-based generator, value k of stream `key` is
// mix(key + k * gamma). Sample i draws counters 8i .. 8i+7, so no state is shared.
constexpr std::uint64_t kGamma = 0x9E3779B97F4A7C15ull;
inline std::uint64_t mix64(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

class SampleRandom {
 public:
  SampleRandom(std::uint64_t key, std::uint64_t sample) : key_(key), counter_(sample * 8) {}
  // Uniform in [0, 1), 53 random bits.
  double uniform() {
    return static_cast<double>(mix64(key_ + ++counter_ * kGamma) >> 11) * 0x1.0p-53;
  }
  double gaussian() {  // Box-Muller; 1 - u is in (0, 1] so the log is finite
    const double r = std::sqrt(-2.0 * std::log(1.0 - uniform()));
    return r * std::cos(2.0 * std::numbers::pi * uniform());
  }

 private:
  std::uint64_t key_;
  std::uint64_t counter_;
};

using Vec3 = Vec3;

Vec3 to_double(const std::array<float, 3>& v) { return {v[0], v[1], v[2]}; }

struct Face {
  Vec3 a, ab, ac;  // origin and edges
  std::array<float, 3> normal;
};

// Triangle geometry, the cumulative areas (the sampling CDF) and summary statistics.
struct SamplingTable {
  std::vector<Face> faces;
  std::vector<double> cumulative_area;
  std::size_t last_positive = 0;  // last triangle with area, for CDF round-off at the top
  // guide[k]: the first triangle whose cumulative area exceeds k / guide.size() of the total,
  // so a lookup scans a step or two instead of a binary search over all triangles.
  std::vector<std::uint32_t> guide;
  SampleStats stats;
  Vec3 lo, hi;  // the vertices' bounding box
};

void build_guide(SamplingTable& table) {
  const std::size_t n = table.cumulative_area.size();
  table.guide.resize(n);
  std::size_t face = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const double threshold = table.stats.area * static_cast<double>(k) / static_cast<double>(n);
    while (face + 1 < n && table.cumulative_area[face] <= threshold) ++face;
    table.guide[k] = static_cast<std::uint32_t>(face);
  }
}

SamplingTable build_table(const io::TriangleMesh& mesh) {
  SamplingTable table;
  const std::size_t n = mesh.triangles.size();
  table.faces.resize(n);
  table.cumulative_area.resize(n);
  double total = 0;
  for (std::size_t t = 0; t < n; ++t) {
    const auto& tri = mesh.triangles[t];
    for (std::uint32_t v : tri)
      if (v >= mesh.vertices.size())
        quadrics::fail("sample",
                       "triangle " + std::to_string(t) + " has an out-of-range vertex index");
    Face& f = table.faces[t];
    f.a = to_double(mesh.vertices[tri[0]]);
    const Vec3 b = to_double(mesh.vertices[tri[1]]), c = to_double(mesh.vertices[tri[2]]);
    for (int k = 0; k < 3; ++k) f.ab[k] = b[k] - f.a[k], f.ac[k] = c[k] - f.a[k];
    const Vec3 cross = {f.ab[1] * f.ac[2] - f.ab[2] * f.ac[1],
                        f.ab[2] * f.ac[0] - f.ab[0] * f.ac[2],
                        f.ab[0] * f.ac[1] - f.ab[1] * f.ac[0]};
    const double length =
        std::sqrt(cross[0] * cross[0] + cross[1] * cross[1] + cross[2] * cross[2]);
    double area = 0.5 * length;
    if (!(area > 0) || !std::isfinite(area)) {
      area = 0;
      ++table.stats.degenerate_triangles;
      f.normal = {0, 0, 0};
    } else {
      f.normal = {static_cast<float>(cross[0] / length), static_cast<float>(cross[1] / length),
                  static_cast<float>(cross[2] / length)};
      table.last_positive = t;
    }
    total += area;
    table.cumulative_area[t] = total;
  }
  if (!(total > 0))
    quadrics::fail("sample",
                   "the mesh has no area (" + std::to_string(n) + " triangles, all degenerate)");
  table.stats.area = total;
  build_guide(table);
  Vec3& lo = table.lo;
  Vec3& hi = table.hi;
  lo.fill(std::numeric_limits<double>::infinity());
  hi.fill(-std::numeric_limits<double>::infinity());
  for (const auto& v : mesh.vertices)
    for (int k = 0; k < 3; ++k)
      lo[k] = std::min<double>(lo[k], v[k]), hi[k] = std::max<double>(hi[k], v[k]);
  table.stats.diagonal =
      std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                (hi[2] - lo[2]) * (hi[2] - lo[2]));
  return table;
}

// The first triangle whose cumulative area exceeds u * total: zero-area triangles own an empty
// interval, so they are never chosen. Starts at the guide entry and corrects both ways, so the
// result is exactly that of a binary search whatever the rounding of the guide thresholds.
std::size_t pick_face(const SamplingTable& table, double u) {
  const double r = u * table.stats.area;
  const std::vector<double>& cdf = table.cumulative_area;
  const std::size_t n = cdf.size();
  std::size_t i =
      table.guide[std::min(n - 1, static_cast<std::size_t>(u * static_cast<double>(n)))];
  while (i > 0 && cdf[i - 1] > r) --i;
  while (i < n && cdf[i] <= r) ++i;
  return i < n ? i : table.last_positive;
}

// A noise too large for floats (sigma 1e300) would write a cloud of infinities.
void check_noisy_points_finite(const io::PointCloud& cloud, double sigma) {
  for (std::size_t i = 0; i < cloud.size(); ++i)
    if (!std::isfinite(cloud.x[i]) || !std::isfinite(cloud.y[i]) || !std::isfinite(cloud.z[i])) {
      char sigma_text[32];
      std::snprintf(sigma_text, sizeof sigma_text, "%g", sigma);
      quadrics::fail("sample", std::string("the noise (sigma ") + sigma_text +
                                   ", the noise fraction times the diagonal) moves point " +
                                   std::to_string(i) +
                                   " beyond float range: the noisy points must stay finite");
    }
}

// Appends the outliers of SampleOptions::outliers: point j draws from its own stream (seeded
// apart from the surface samples'), so the result does not depend on the thread count.
void add_outliers(const SamplingTable& table, const SampleOptions& options, io::PointCloud& cloud) {
  const auto extra =
      static_cast<std::size_t>(std::llround(options.outliers * double(options.count)));
  if (extra == 0) return;
  const std::uint64_t key = mix64(options.seed ^ 0x0B71E55ull);
  const std::size_t first = cloud.size();
  for (std::vector<float>* v : {&cloud.x, &cloud.y, &cloud.z, &cloud.nx, &cloud.ny, &cloud.nz})
    v->resize(first + extra);
  tbb::parallel_for(std::size_t(0), extra, [&](std::size_t j) {
    SampleRandom random(key, j);
    Vec3 p;
    for (int k = 0; k < 3; ++k) p[k] = table.lo[k] + random.uniform() * (table.hi[k] - table.lo[k]);
    // A uniform direction: z uniform in [-1, 1], the azimuth uniform.
    const double z = 2 * random.uniform() - 1, phi = 2 * std::numbers::pi * random.uniform();
    const double r = std::sqrt(std::max(0.0, 1 - z * z));
    const std::size_t i = first + j;
    cloud.x[i] = float(p[0]), cloud.y[i] = float(p[1]), cloud.z[i] = float(p[2]);
    cloud.nx[i] = float(r * std::cos(phi)), cloud.ny[i] = float(r * std::sin(phi));
    cloud.nz[i] = float(z);
  });
}

}  // namespace

io::PointCloud sample_mesh(const io::TriangleMesh& mesh, const SampleOptions& options,
                           SampleStats* stats) {
  if (options.count == 0) quadrics::fail("sample", "the sample count must be positive");
  if (!std::isfinite(options.outliers) || options.outliers < 0)
    quadrics::fail("sample", "the outlier fraction must be a finite value >= 0");
  if (!std::isfinite(options.noise) || options.noise < 0)
    quadrics::fail("sample", "the noise must be a finite value >= 0");
  if (mesh.triangles.empty()) quadrics::fail("sample", "the mesh has no triangles");
  const SamplingTable table = build_table(mesh);
  const double sigma = options.noise * table.stats.diagonal;
  const std::uint64_t key = mix64(options.seed ^ 0x5A3D1E5EEDull);

  io::PointCloud cloud;
  const std::size_t n = options.count;
  for (std::vector<float>* v : {&cloud.x, &cloud.y, &cloud.z, &cloud.nx, &cloud.ny, &cloud.nz}) {
    io::reserve_huge(*v, n);
    v->resize(n);
  }
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096),
                    [&](const tbb::blocked_range<std::size_t>& range) {
                      for (std::size_t i = range.begin(); i != range.end(); ++i) {
                        SampleRandom random(key, i);
                        const Face& f = table.faces[pick_face(table, random.uniform())];
                        // Uniform barycentrics: sqrt warps the first coordinate to the triangle's
                        // density.
                        const double s = std::sqrt(random.uniform());
                        const double v = random.uniform();
                        const double b = s * (1.0 - v), c = s * v;
                        const double offset = sigma > 0 ? sigma * random.gaussian() : 0.0;
                        Vec3 p;
                        for (int k = 0; k < 3; ++k)
                          p[k] = f.a[k] + b * f.ab[k] + c * f.ac[k] + offset * f.normal[k];
                        cloud.x[i] = util::narrow_to_float(p[0]);
                        cloud.y[i] = util::narrow_to_float(p[1]);
                        cloud.z[i] = util::narrow_to_float(p[2]);
                        cloud.nx[i] = f.normal[0];
                        cloud.ny[i] = f.normal[1];
                        cloud.nz[i] = f.normal[2];
                      }
                    });
  check_noisy_points_finite(cloud, sigma);
  add_outliers(table, options, cloud);
  if (stats) *stats = table.stats;
  return cloud;
}

}  // namespace quadrics::mesh
