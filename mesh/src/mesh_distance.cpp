#include "mesh/mesh_distance.hpp"

#include <cstring>

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>
#include "util/error.hpp"

namespace quadrics::mesh {
namespace {

using V3 = std::array<double, 3>;

V3 sub(const V3& a, const V3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
double dot(const V3& a, const V3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
V3 axpy(const V3& a, double s, const V3& d) {
  return {a[0] + s * d[0], a[1] + s * d[1], a[2] + s * d[2]};
}
double distance2(const V3& a, const V3& b) {
  const V3 d = sub(a, b);
  return dot(d, d);
}
V3 vertex(const io::TriangleMesh& mesh, std::uint32_t i) {
  const auto& v = mesh.vertices[i];
  return {v[0], v[1], v[2]};
}

struct QueryState {
  const io::TriangleMesh* mesh;
  const std::uint32_t* kept;
  V3 point;
  double best2;
};

bool closest_triangle(RTCPointQueryFunctionArguments* args) {
  auto* state = static_cast<QueryState*>(args->userPtr);
  const auto& tri = state->mesh->triangles[state->kept[args->primID]];
  const V3 q =
      closest_point_on_triangle(state->point, vertex(*state->mesh, tri[0]),
                                vertex(*state->mesh, tri[1]), vertex(*state->mesh, tri[2]));
  const double d2 = distance2(q, state->point);
  if (d2 >= state->best2) return false;
  state->best2 = d2;
  args->query->radius = float(std::sqrt(d2)) * (1 + 1e-6f);  // float radius must not cut it off
  return true;
}

}  // namespace

V3 closest_point_on_triangle(const V3& p, const V3& a, const V3& b, const V3& c) {
  const V3 ab = sub(b, a), ac = sub(c, a), ap = sub(p, a);
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const V3 bp = sub(p, b);
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return axpy(a, d1 / (d1 - d3), ab);
  const V3 cp = sub(p, c);
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return axpy(a, d2 / (d2 - d6), ac);
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return axpy(b, (d4 - d3) / ((d4 - d3) + (d5 - d6)), sub(c, b));
  const double denom = 1 / (va + vb + vc);
  return axpy(axpy(a, vb * denom, ab), vc * denom, ac);
}

MeshDistance::MeshDistance(const io::TriangleMesh& mesh) : mesh_(mesh) {
  if (mesh.triangles.empty()) quadrics::fail("mesh distance", "the mesh has no triangles");
  std::vector<std::array<std::uint32_t, 3>> indices;
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    const V3 a = vertex(mesh, tri[0]), u = sub(vertex(mesh, tri[1]), a),
             w = sub(vertex(mesh, tri[2]), a);
    const V3 n{u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
    if (dot(n, n) == 0) continue;
    kept_.push_back(std::uint32_t(t));
    indices.push_back(tri);
  }
  if (kept_.empty()) quadrics::fail("mesh distance", "every triangle of the mesh has zero area");
  device_ = rtcNewDevice(nullptr);
  if (!device_) quadrics::fail("mesh distance", "cannot create an Embree device");
  scene_ = rtcNewScene(device_);
  RTCGeometry geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
  rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                             mesh.vertices.data(), 0, sizeof(float) * 3, mesh.vertices.size());
  // Embree copies a non-shared buffer: the kept triangles need not outlive the build.
  auto* index = static_cast<std::uint32_t*>(rtcSetNewGeometryBuffer(
      geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, sizeof(std::uint32_t) * 3, indices.size()));
  if (!index) quadrics::fail("mesh distance", "cannot allocate Embree's index buffer");
  std::memcpy(index, indices.data(), indices.size() * sizeof(indices[0]));
  rtcCommitGeometry(geom);
  rtcAttachGeometry(scene_, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(scene_);
  if (rtcGetDeviceError(device_) != RTC_ERROR_NONE)
    quadrics::fail("mesh distance", "Embree failed to build the triangle BVH");
}

MeshDistance::~MeshDistance() {
  if (scene_) rtcReleaseScene(scene_);
  if (device_) rtcReleaseDevice(device_);
}

double MeshDistance::distance(const V3& p) const {
  QueryState state{&mesh_, kept_.data(), p, std::numeric_limits<double>::infinity()};
  RTCPointQuery query{};
  query.x = float(p[0]), query.y = float(p[1]), query.z = float(p[2]);
  query.radius = std::numeric_limits<float>::infinity();
  query.time = 0;
  RTCPointQueryContext context;
  rtcInitPointQueryContext(&context);
  rtcPointQuery(scene_, &query, &context, closest_triangle, &state);
  return std::sqrt(state.best2);
}

DistanceSummary summarize_distances(const MeshDistance& to_mesh, std::span<const float> x,
                                    std::span<const float> y, std::span<const float> z) {
  if (x.empty()) return {};
  // Fixed-size chunks, combined in index order, keep the floating-point sum deterministic.
  constexpr std::size_t chunk = 4096;
  const std::size_t chunks = (x.size() + chunk - 1) / chunk;
  std::vector<DistanceSummary> partial(chunks);
  tbb::parallel_for(std::size_t(0), chunks, [&](std::size_t c) {
    DistanceSummary s;
    const std::size_t end = std::min(x.size(), (c + 1) * chunk);
    for (std::size_t i = c * chunk; i < end; ++i) {
      const double d = to_mesh.distance({x[i], y[i], z[i]});
      s.mean += d;
      s.max = std::max(s.max, d);
    }
    partial[c] = s;
  });
  DistanceSummary total;
  for (const auto& s : partial) {
    total.mean += s.mean;
    total.max = std::max(total.max, s.max);
  }
  total.mean /= double(x.size());
  return total;
}

double vertex_box_diagonal(const io::TriangleMesh& mesh) {
  std::array<double, 3> lo{INFINITY, INFINITY, INFINITY}, hi{-INFINITY, -INFINITY, -INFINITY};
  for (const auto& v : mesh.vertices)
    for (int a = 0; a < 3; ++a)
      lo[a] = std::min(lo[a], double(v[a])), hi[a] = std::max(hi[a], double(v[a]));
  return std::hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
}

}  // namespace quadrics::mesh
