// Sharp features against smooth fits (issue 14's floors): each synthetic solid of
// test_support/solids.hpp sampled (area-uniform, exact face normals), reconstructed at the
// defaults with and without sharp features, and measured against the solid itself:
// - normals: 3 views rendered (1 spp, Embree) against the solid's flat-shaded mesh: the share of
//   pixels whose normals differ by more than 10 degrees, and the mean angle;
// - crease normals: at the samples within 1% of the diagonal from a crease (a mesh edge whose
//   faces meet at more than 30 degrees), the angle between grad f there and the true normal;
// - Hausdorff and Chamfer of `quadrics mesh`'s output (blended, --resolution R) to the solid;
// - functions, edge and corner cells, leaves over the error at the depth or point limit;
// - Mrays/s of the 3 views (4 spp), features on over features off, in the same run.
//
// Usage: bench_features [--points N=200000] [--resolution R=512] [--size PX=384] [--solid NAME]
#include <tbb/global_control.h>

#include <unistd.h>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <string>
#include <vector>

#include "io/cloud_io.hpp"
#include "io/triangle_mesh.hpp"
#include "mesh/mesh_distance.hpp"
#include "mesh/polygonize.hpp"
#include "mesh/sampler.hpp"
#include "reconstruct/reconstruct.hpp"
#include "renderer/compare.hpp"
#include "renderer/embree_tracer.hpp"
#include "renderer/render.hpp"
#include "test_support/solids.hpp"

namespace {

using namespace quadrics;

constexpr int kThreads = 2;
constexpr double kCreaseDegrees = 30;
constexpr double kCreaseBand = 0.01;  // of the diagonal

struct Options {
  std::size_t points = 200000;
  int resolution = 512;
  int size = 384;
  std::string solid;           // only this one (solids.hpp's name), or all
  std::filesystem::path keep;  // where to leave each solid's mesh, cloud and models, if set
};

struct Segment {
  Vec3 a, b;
};

Vec3 vertex(const io::TriangleMesh& m, std::uint32_t i) {
  return {m.vertices[i][0], m.vertices[i][1], m.vertices[i][2]};
}

Vec3 face_normal(const io::TriangleMesh& m, const std::array<std::uint32_t, 3>& t) {
  return (vertex(m, t[1]) - vertex(m, t[0])).cross(vertex(m, t[2]) - vertex(m, t[0])).normalized();
}

// Edges whose two faces meet at more than kCreaseDegrees.
std::vector<Segment> creases(const io::TriangleMesh& m) {
  std::vector<Segment> out;
  for (std::size_t i = 0; i < m.triangles.size(); ++i)
    for (std::size_t j = i + 1; j < m.triangles.size(); ++j) {
      int shared[2], count = 0;
      for (std::uint32_t a : m.triangles[i])
        for (std::uint32_t b : m.triangles[j])
          if (a == b && count < 2) shared[count++] = int(a);
      if (count != 2) continue;
      const double c = face_normal(m, m.triangles[i]).dot(face_normal(m, m.triangles[j]));
      if (c < std::cos(kCreaseDegrees * M_PI / 180))
        out.push_back({vertex(m, std::uint32_t(shared[0])), vertex(m, std::uint32_t(shared[1]))});
    }
  return out;
}

double segment_distance(const Vec3& p, const Segment& s) {
  const Vec3 d = s.b - s.a;
  const double t = std::clamp((p - s.a).dot(d) / d.squaredNorm(), 0.0, 1.0);
  return (p - (s.a + t * d)).norm();
}

renderer::World load(const std::filesystem::path& file, bool smooth) {
  renderer::SceneDesc scene = renderer::scene_for_input(file);
  for (auto& o : scene.objects) o.shape.smooth = smooth;
  return renderer::load_world(scene, {});
}

renderer::CameraDesc view(const Box3& b, int v) {
  const Vec3 dirs[3] = {{1, 0.7, 0.45}, {-0.5, 0.9, -1}, {0.3, -0.8, 1}};
  renderer::CameraDesc c;
  c.look_at = b.center();
  c.eye =
      b.center() + 1.2 * b.size().norm() / std::sin(20 * M_PI / 180) * 0.5 * dirs[v].normalized();
  return c;
}

renderer::ImageFile draw(const renderer::World& world, const renderer::CameraDesc& desc, int size,
                         int spp, renderer::RenderStats& stats) {
  const renderer::EmbreeTracer tracer(world, 16, 0);
  const renderer::Camera camera(desc, size, size);
  const renderer::Lighting lighting = make_lighting(renderer::SceneDesc{}, camera, world.bounds);
  renderer::RenderOptions o;
  o.width = o.height = size;
  o.spp = spp;
  o.progress = false;
  renderer::ImageFile f;
  f.fb = renderer::render(world, tracer, camera, lighting, o, stats);
  f.has_alpha = f.has_normal = f.has_aovs = true;
  return f;
}

struct Row {
  std::size_t functions = 0, edge = 0, corner = 0, over_error = 0;
  double far = 0, mean_angle = 0, crease_angle = 0, hausdorff = 0, chamfer = 0, mrays = 0;
};

Row measure(const test::NamedSolid& solid, const io::PointCloud& cloud, bool features,
            const std::filesystem::path& truth_file, const Options& opt) {
  Row row;
  core::ReconstructOptions ro;
  if (!features) ro.sharp_angle = 0;
  reconstruction::ReconstructStats stats;
  const core::Model model = reconstruction::reconstruct(cloud, ro, &stats);
  row.functions = stats.leaves, row.edge = stats.edge, row.corner = stats.corner;
  row.over_error = stats.leaves_at_max_depth + stats.leaves_few_points;
  const auto qsm = std::filesystem::temp_directory_path() /
                   ("bench_features_" + std::to_string(::getpid()) + ".qsm");
  core::save_model(qsm, model);
  if (!opt.keep.empty())
    std::filesystem::copy_file(qsm, opt.keep / (solid.name + (features ? ".on.qsm" : ".off.qsm")),
                               std::filesystem::copy_options::overwrite_existing);
  const renderer::World world = load(qsm, true);
  const renderer::World truth = load(truth_file, false);
  renderer::RenderStats ignored, timed;
  double angle_sum = 0;
  std::size_t far = 0, pixels = 0;
  for (int v = 0; v < 3; ++v) {
    const renderer::CameraDesc c = view(truth.bounds, v);
    const renderer::CompareResult r = renderer::compare_images(
        draw(world, c, opt.size, 1, ignored), draw(truth, c, opt.size, 1, ignored));
    angle_sum += r.mean_normal_angle * double(r.normal_pixels);
    far += r.far_normal_pixels, pixels += r.normal_pixels;
    draw(world, c, opt.size, 4, timed);
  }
  row.far = pixels ? double(far) / double(pixels) : 1;
  row.mean_angle = pixels ? angle_sum / double(pixels) : 180;
  row.mrays = double(timed.rays()) / timed.seconds * 1e-6;
  // Crease normals at the samples (the cloud is in the solid's coordinates, as the model).
  const auto set = core::CellSet::cut(model);
  const std::vector<Segment> edges = creases(solid.mesh);
  const double diagonal = mesh::vertex_box_diagonal(solid.mesh);
  double crease_sum = 0;
  std::size_t crease_count = 0;
  for (std::size_t i = 0; i < cloud.size(); i += 4) {
    const Vec3 p = cloud.point(i);
    double d = INFINITY;
    for (const Segment& s : edges) d = std::min(d, segment_distance(p, s));
    if (!(d < kCreaseBand * diagonal)) continue;
    const Vec3 q = set->transform().to_normalized(p);
    std::uint32_t k = 0;
    for (std::uint32_t j = 0; j < set->size(); ++j)
      if ((*set)[j].surface.box.contains(q)) k = j;
    const Vec3 g = set->gradient(k, q).normalized();
    const Vec3 n = cloud.normal(i);
    crease_sum += std::atan2(g.cross(n).norm(), g.dot(n)) * 180 / M_PI;
    ++crease_count;
  }
  row.crease_angle = crease_count ? crease_sum / double(crease_count) : 0;
  mesh::PolygonizeOptions po;
  po.resolution = opt.resolution;
  const io::TriangleMesh surface = mesh::polygonize_model(model, std::nullopt, po);
  const mesh::MeshDistance to_truth(solid.mesh), to_surface(surface);
  const io::PointCloud on_surface = mesh::sample_mesh(surface, {200000, 0.0, 1});
  const io::PointCloud on_truth = mesh::sample_mesh(solid.mesh, {200000, 0.0, 1});
  const auto forward = summarize_distances(to_truth, on_surface.x, on_surface.y, on_surface.z);
  const auto backward = summarize_distances(to_surface, on_truth.x, on_truth.y, on_truth.z);
  row.hausdorff = std::max(forward.max, backward.max) / diagonal;
  row.chamfer = 0.5 * (forward.mean + backward.mean) / diagonal;
  std::filesystem::remove(qsm);
  return row;
}

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (i + 1 >= argc) throw std::runtime_error("bench_features: " + a + " needs a value");
    if (a == "--points")
      o.points = std::stoul(argv[++i]);
    else if (a == "--resolution")
      o.resolution = std::stoi(argv[++i]);
    else if (a == "--size")
      o.size = std::stoi(argv[++i]);
    else if (a == "--solid")
      o.solid = argv[++i];
    else if (a == "--keep")
      o.keep = argv[++i];
    else
      throw std::runtime_error("bench_features: unknown option " + a);
  }
  return o;
}

}  // namespace

int main(int argc, char** argv) try {
  const Options opt = parse(argc, argv);
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, kThreads);
  std::printf(
      "| solid | features | functions (edge, corner) | over error at a limit | normals > 10 deg | "
      "mean normal angle | crease normal angle | Hausdorff | Chamfer | Mrays/s |\n"
      "|---|---|---|---|---|---|---|---|---|---|\n");
  for (const test::NamedSolid& solid : test::sharp_solids()) {
    if (!opt.solid.empty() && solid.name != opt.solid) continue;
    const auto truth_file = std::filesystem::temp_directory_path() /
                            ("bench_features_" + std::to_string(::getpid()) + ".off");
    io::write_mesh(truth_file, solid.mesh);
    mesh::SampleOptions so;
    so.count = opt.points;
    so.seed = 1;
    const io::PointCloud cloud = mesh::sample_mesh(solid.mesh, so);
    if (!opt.keep.empty()) {
      std::filesystem::create_directories(opt.keep);
      io::write_mesh(opt.keep / (solid.name + ".off"), solid.mesh);
      io::write_ply_cloud(opt.keep / (solid.name + ".ply"), cloud);
    }
    const Row on = measure(solid, cloud, true, truth_file, opt);
    const Row off = measure(solid, cloud, false, truth_file, opt);
    for (const auto& [name, r] : {std::pair{"on", on}, std::pair{"off", off}})
      std::printf(
          "| %s | %s | %zu (%zu, %zu) | %zu | %.3f%% | %.2f deg | %.2f deg | %.2e | %.2e | %.1f%s "
          "|\n",
          solid.name.c_str(), name, r.functions, r.edge, r.corner, r.over_error, 100 * r.far,
          r.mean_angle, r.crease_angle, r.hausdorff, r.chamfer, r.mrays,
          std::string(name) == "on"
              ? (" (" + std::to_string(on.mrays / off.mrays).substr(0, 4) + "x)").c_str()
              : "");
    std::filesystem::remove(truth_file);
    std::fflush(stdout);  // one solid takes minutes: show its rows as they come
  }
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "%s\n", e.what());
  return 1;
}
