// Leaks of a reconstructed closed surface: rays from a point inside the ground-truth mesh in
// every direction (six 90-degree cube-map views) through Embree with the quadrics plugin; a
// ray that hits nothing escaped through a crack. Also "ghost" hits: a subsample of the hits
// measured against the ground-truth mesh (MeshDistance), those farther than 0.01 of its
// diagonal counted.
//
// Usage: bench_leaks MODEL.qsm GROUND_TRUTH_MESH [--rays N=1000000] [--no-blend]
// The model is in the mesh's coordinates (quadrics sample + reconstruct keep them). The inside
// point: the mesh's bounding-box center if ray parity against the mesh says inside, else the
// deepest inside point among candidates on axis-aligned lines through the center.
#include <embree3/rtcore.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <optional>
#include <string>
#include <vector>

#include "embree_quadrics/embree_quadrics.hpp"
#include "io/triangle_mesh.hpp"
#include "mesh/mesh_distance.hpp"
#include "quadric_core/cell_set.hpp"
#include "quadric_core/model.hpp"

namespace {

constexpr int kThreads = 2;
constexpr std::size_t kGhostSamples = 10000;
constexpr double kGhostFraction = 0.01;  // of the mesh's diagonal

struct Options {
  std::string model, mesh;
  long rays = 1000000;
  bool blend = true;
};

std::optional<Options> parse(int argc, char** argv) {
  Options o;
  std::vector<std::string> positional;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--no-blend") {
      o.blend = false;
    } else if (a == "--rays" && i + 1 < argc) {
      char* end = nullptr;
      o.rays = std::strtol(argv[++i], &end, 10);
      if (*end != 0 || o.rays < 6) return std::nullopt;
    } else if (!a.empty() && a[0] == '-') {
      return std::nullopt;
    } else {
      positional.push_back(a);
    }
  }
  if (positional.size() != 2) return std::nullopt;
  o.model = positional[0], o.mesh = positional[1];
  return o;
}

// The ground-truth mesh as Embree triangles (its own copy of the buffers).
RTCScene mesh_scene(RTCDevice device, const quadrics::io::TriangleMesh& mesh) {
  RTCScene scene = rtcNewScene(device);
  RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(
      g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), mesh.vertices.size()));
  std::memcpy(v, mesh.vertices.data(), mesh.vertices.size() * 3 * sizeof(float));
  auto* t = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
      g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), mesh.triangles.size()));
  std::memcpy(t, mesh.triangles.data(), mesh.triangles.size() * 3 * sizeof(unsigned));
  rtcCommitGeometry(g);
  rtcAttachGeometry(scene, g);
  rtcReleaseGeometry(g);
  rtcCommitScene(scene);
  return scene;
}

RTCRayHit make_ray(const quadrics::Vec3& o, const std::array<double, 3>& d, float tnear) {
  RTCRayHit rh{};
  rh.ray.org_x = float(o[0]), rh.ray.org_y = float(o[1]), rh.ray.org_z = float(o[2]);
  rh.ray.dir_x = float(d[0]), rh.ray.dir_y = float(d[1]), rh.ray.dir_z = float(d[2]);
  rh.ray.tnear = tnear;
  rh.ray.tfar = INFINITY;
  rh.ray.mask = 0xFFFFFFFFu;
  rh.hit.geomID = rh.hit.primID = rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  return rh;
}

// Whether p is inside the mesh: the parity of the crossings along a few skew directions, by
// majority (a ray through an edge or vertex may count one crossing twice or none).
bool inside_mesh(RTCScene scene, const quadrics::Vec3& p, double diagonal) {
  static constexpr std::array<std::array<double, 3>, 5> kDirections{{{0.8273, 0.3312, 0.4537},
                                                                     {-0.2718, 0.9161, -0.2947},
                                                                     {0.1414, -0.4142, 0.8989},
                                                                     {-0.6931, -0.5772, 0.4318},
                                                                     {0.3679, 0.1732, -0.9136}}};
  int odd = 0;
  for (const auto& d : kDirections) {
    int crossings = 0;
    float tnear = 0;
    for (int guard = 0; guard < 100000; ++guard) {
      RTCIntersectContext ctx;
      rtcInitIntersectContext(&ctx);
      RTCRayHit rh = make_ray(p, d, tnear);
      rtcIntersect1(scene, &ctx, &rh);
      if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) break;
      ++crossings;
      tnear = rh.ray.tfar + float(1e-7 * diagonal);
    }
    odd += crossings % 2;
  }
  return 2 * odd > int(kDirections.size());
}

quadrics::Vec3 inside_point(RTCScene scene, const quadrics::io::TriangleMesh& mesh,
                            const quadrics::mesh::MeshDistance& distance, const quadrics::Box3& b) {
  const quadrics::Vec3 center = b.center();
  if (inside_mesh(scene, center, b.diagonal())) return center;
  std::optional<quadrics::Vec3> best;
  double best_depth = 0;
  for (int a = 0; a < 3; ++a)
    for (int k = -19; k <= 19; ++k) {
      quadrics::Vec3 p = center;
      p[a] += 0.025 * k * b.extent(a);
      if (!inside_mesh(scene, p, b.diagonal())) continue;
      const double depth = distance.distance({p[0], p[1], p[2]});
      if (!best || depth > best_depth) best = p, best_depth = depth;
    }
  if (!best)
    throw std::runtime_error("no point inside " + std::to_string(mesh.triangles.size()) +
                             "-triangle mesh found on the axis lines through its center");
  return *best;
}

// Direction of ray i of `side` x `side` on cube face f (axis f / 2, sign by f % 2).
std::array<double, 3> cube_direction(int face, int side, int x, int y) {
  const int axis = face / 2;
  const double sign = face % 2 ? -1.0 : 1.0;
  const double u = (x + 0.5) / side * 2 - 1, v = (y + 0.5) / side * 2 - 1;
  std::array<double, 3> d{};
  d[axis] = sign;
  d[(axis + 1) % 3] = u;
  d[(axis + 2) % 3] = v;
  return d;
}

// Whether the finest leaf of the model's tree holding p (normalized frame) has no fit; points
// outside the root box count as empty.
bool empty_leaf_at(const quadrics::core::Model& model, const quadrics::Vec3& p) {
  if (!model.root_box().contains(p)) return true;
  std::uint32_t n = 0;
  while (!model.nodes[n].is_leaf()) {
    const quadrics::core::TreeNode& node = model.nodes[n];
    n = node.first_child + (p[node.split_axis] >= node.split ? 1 : 0);
  }
  return !model.nodes[n].has_fit();
}

int run(const Options& opt) {
  const quadrics::io::TriangleMesh mesh = quadrics::io::read_mesh(opt.mesh);
  quadrics::Box3 bounds;
  for (const auto& v : mesh.vertices) bounds.extend(quadrics::Vec3{v[0], v[1], v[2]});
  const double diagonal = bounds.diagonal();

  embree_quadrics::Device device;
  RTCScene truth = mesh_scene(device.get(), mesh);
  const quadrics::mesh::MeshDistance to_mesh(mesh);
  const quadrics::Vec3 origin = inside_point(truth, mesh, to_mesh, bounds);
  const double clearance = to_mesh.distance({origin[0], origin[1], origin[2]});

  const quadrics::core::Model model = quadrics::core::load_model(opt.model);
  const auto cells = quadrics::core::CellSet::cut(model, std::nullopt, opt.blend);
  const embree_quadrics::QuadricGeometry geometry(device.get(), cells);
  embree_quadrics::Scene scene(device.get());
  geometry.attach(scene.get());
  scene.commit();
  device.check();

  const int side = std::max(1, int(std::lround(std::sqrt(double(opt.rays) / 6))));
  const std::size_t per_face = std::size_t(side) * side, count = 6 * per_face;
  std::vector<unsigned char> hit(count, 0);
  std::vector<std::array<float, 3>> points(count);
  std::vector<unsigned> prim(count, 0);
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, kThreads);
  const auto start = std::chrono::steady_clock::now();
  tbb::parallel_for(std::size_t(0), std::size_t(6 * side), [&](std::size_t row) {
    const int face = int(row / side), y = int(row % side);
    for (int x = 0; x < side; ++x) {
      const std::size_t i = face * per_face + std::size_t(y) * side + x;
      RTCIntersectContext ctx;
      rtcInitIntersectContext(&ctx);
      RTCRayHit rh = make_ray(origin, cube_direction(face, side, x, y), 0);
      rtcIntersect1(scene.get(), &ctx, &rh);
      if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) continue;
      hit[i] = 1;
      prim[i] = rh.hit.primID;
      for (int a = 0; a < 3; ++a)
        points[i][a] =
            float(double((&rh.ray.org_x)[a]) + double(rh.ray.tfar) * double((&rh.ray.dir_x)[a]));
    }
  });
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  device.check();

  // Where an escaped ray crosses the ground truth: in a leaf of the model without a fit (a
  // hole of the reconstruction, which no blend closes) or in a fitted one (a crack).
  std::size_t escaped = 0, through_empty = 0, near_root_faces = 0, kinds[3] = {0, 0, 0};
  std::vector<std::size_t> hits;
  for (std::size_t i = 0; i < count; ++i) {
    if (hit[i]) {
      hits.push_back(i);
      continue;
    }
    ++escaped;
    const int face = int(i / per_face), y = int(i % per_face) / side, x = int(i % side);
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    const auto d = cube_direction(face, side, x, y);
    RTCRayHit rh = make_ray(origin, d, 0);
    rtcIntersect1(truth, &ctx, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) continue;
    quadrics::Vec3 p;
    for (int a = 0; a < 3; ++a)
      p[a] = double((&rh.ray.org_x)[a]) + double(rh.ray.tfar) * double((&rh.ray.dir_x)[a]);
    const quadrics::Vec3 q = model.transform.to_normalized(p);
    through_empty += empty_leaf_at(model, q);
    // Within 1% of the root box's extent of one of its faces: the surface may leave the box.
    const quadrics::Box3 root = model.root_box();
    bool near = false;
    for (int a = 0; a < 3; ++a)
      near |= std::min(q[a] - root.lo[a], root.hi[a] - q[a]) < 0.01 * root.extent(a);
    near_root_faces += near;
    if (!empty_leaf_at(model, q)) {
      std::uint32_t n = 0;
      while (!model.nodes[n].is_leaf()) {
        const quadrics::core::TreeNode& node = model.nodes[n];
        n = node.first_child + (q[node.split_axis] >= node.split ? 1 : 0);
      }
      ++kinds[std::min<std::uint32_t>(2, std::uint32_t(model.nodes[n].surface.kind))];
    }
  }
  // Where the hits lie: how many fitted cells weigh there (one: the cell's own quadric, by the
  // quadratic formula; more: a band, by the Bernstein search), or in a filler (a cap).
  std::size_t one_cell = 0, in_band = 0, on_caps = 0;
  if (const quadrics::core::Blend* blend = cells->blend()) {
    for (const std::size_t i : hits) {
      const quadrics::Vec3 q =
          model.transform.to_normalized(quadrics::Vec3{points[i][0], points[i][1], points[i][2]});
      const std::uint32_t k = prim[i];
      if ((*cells)[k].surface.kind == quadrics::core::CellKind::Filler) {
        ++on_caps;
        continue;
      }
      int weighing = 0;
      auto count_cell = [&](std::uint32_t j) {
        if ((*cells)[j].surface.kind == quadrics::core::CellKind::Filler) return;
        const quadrics::Box3& g = blend->grown_box(j);
        bool inside = true;
        for (int a = 0; a < 3; ++a) inside &= q[a] > g.lo[a] && q[a] < g.hi[a];
        weighing += inside;
      };
      count_cell(k);
      for (const std::uint32_t j : blend->neighbors(k)) count_cell(j);
      ++(weighing > 1 ? in_band : one_cell);
    }
  }
  // Ghosts on an even subsample of the hits.
  const std::size_t step = std::max<std::size_t>(1, hits.size() / kGhostSamples);
  std::size_t sampled = 0, ghosts = 0;
  double worst = 0;
  for (std::size_t k = 0; k < hits.size(); k += step) {
    const auto& p = points[hits[k]];
    const double d = to_mesh.distance({p[0], p[1], p[2]});
    ++sampled;
    ghosts += d > kGhostFraction * diagonal;
    worst = std::max(worst, d);
  }
  rtcReleaseScene(truth);

  std::printf("model %s (%zu cells, %s), mesh %s (%zu triangles, diagonal %g)\n", opt.model.c_str(),
              cells->size(), opt.blend ? "blended" : "clipped", opt.mesh.c_str(),
              mesh.triangles.size(), diagonal);
  std::printf("origin %g %g %g (%.4g of the diagonal from the mesh)\n", origin[0], origin[1],
              origin[2], clearance / diagonal);
  std::printf("rays %zu\nescaped %zu\nescaped %% %.4f\nseconds %.3f\n", count, escaped,
              100.0 * double(escaped) / double(count), seconds);
  std::printf("escaped through leaves without a fit %zu (where they cross the mesh)\n",
              through_empty);
  if (cells->blend())
    std::printf(
        "hits where one fitted cell weighs %zu (%.1f%%), in bands %zu (%.1f%%), in fillers %zu\n",
        one_cell, 100.0 * double(one_cell) / double(std::max<std::size_t>(1, hits.size())), in_band,
        100.0 * double(in_band) / double(std::max<std::size_t>(1, hits.size())), on_caps);
  std::printf(
      "escaped near the root box's faces %zu (crossing the mesh within 1%% of its extent); "
      "through fitted leaves: %zu bivariate, %zu general\n",
      near_root_faces, kinds[1], kinds[2]);
  std::printf(
      "ghost hits %zu of %zu sampled (> %g of the diagonal from the mesh), worst %.3g of "
      "the diagonal\n",
      ghosts, sampled, kGhostFraction, worst / diagonal);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::optional<Options> opt = parse(argc, argv);
  if (!opt) {
    std::fprintf(stderr,
                 "usage: bench_leaks MODEL.qsm GROUND_TRUTH_MESH [--rays N=1000000] "
                 "[--no-blend]\n");
    return 2;
  }
  try {
    return run(*opt);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_leaks: %s\n", e.what());
    return 1;
  }
}
