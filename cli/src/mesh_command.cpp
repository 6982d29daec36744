// quadrics mesh model.qsm -o out.ply: polygonize a model's blended surface (marching tetrahedra
// on one grid) or, with --no-blend, its clipped quadrics (per leaf) for viewers and mesh tools.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "commands.hpp"
#include "io/triangle_mesh.hpp"
#include "mesh/polygonize.hpp"
#include "quadric_core/model.hpp"

namespace quadrics::cli {

namespace {

struct MeshArgs {
  std::string model;
  std::string output;
  std::optional<double> error;
  mesh::PolygonizeOptions options;
  bool stats = false;
  bool no_blend = false;
};

// The grid --resolution asks for, bounded up front: its points over the model's root box (the
// blended grid; --no-blend's per-leaf grids hold fewer) at most kMaxGridPoints, about ten
// minutes of polygonizing on two cores (the bunny: ~14M grid points a second).
constexpr double kMaxGridPoints = 1e10;

void check_grid_size(const core::Model& model, int resolution) {
  const Box3 root = model.root_box();
  double longest = 0;
  for (int a = 0; a < 3; ++a) longest = std::max(longest, root.extent(a));
  double points = 1;
  for (int a = 0; a < 3; ++a) points *= resolution * root.extent(a) / longest + 3;
  if (points <= kMaxGridPoints) return;
  const int fits = int(resolution * std::cbrt(kMaxGridPoints / points));
  char text[160];
  std::snprintf(text, sizeof text,
                "%d makes a grid of %.3g points, more than the %.0g allowed (about ten minutes "
                "of polygonizing); at most %d for this model",
                resolution, points, kMaxGridPoints, fits);
  fail("--resolution", text);
}

// Without --error the model's own level, i.e. its finest leaves.
void run_mesh(const MeshArgs& args) {
  const auto start = std::chrono::steady_clock::now();
  const core::Model model = core::load_model(args.model);
  check_grid_size(model, args.options.resolution);
  mesh::PolygonizeOptions options = args.options;
  options.blend = !args.no_blend;
  const double level = args.error.value_or(model.options.error);
  warn_if_no_surface(model, level, args.model);
  const io::TriangleMesh mesh = polygonize_model(model, level, options);
  write_mesh(args.output, mesh);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const core::CutCounts cut = model.counts(level);
  std::printf("mesh: %zu functions at error %g -> %zu vertices, %zu triangles, %.2f s -> %s\n",
              cut.total(), level, mesh.vertices.size(), mesh.triangles.size(), seconds,
              args.output.c_str());
  if (args.stats) {
    const mesh::MeshTopology t = mesh::mesh_topology(mesh);
    std::printf(
        "boundary edges %zu, non-manifold edges %zu, inconsistently oriented edges %zu: "
        "%s\n",
        t.boundary_edges, t.non_manifold_edges, t.inconsistent_edges,
        t.watertight()  ? "watertight"
        : options.blend ? "not watertight (the surface runs into empty cells or out of the "
                          "root box, where it is not defined)"
                        : "not watertight (clipped quadrics of neighbouring cells need not "
                          "meet on their shared faces)");
  }
}

}  // namespace

void add_mesh_command(CLI::App& app) {
  auto args = std::make_shared<MeshArgs>();
  CLI::App* sub = app.add_subcommand(
      "mesh",
      "Polygonize a model (.qsm): marching tetrahedra of the blended surface (the leaves' "
      "quadrics joined into one continuous function, as rendered) on one grid over the root "
      "box, closed (empty leaves and the root box's faces cap it); with --no-blend, of each "
      "leaf's clipped quadric inside its box. Vertices on the surface, normals from its "
      "gradient, faces wound outward. Writes PLY (binary), OFF or OBJ by extension, in the "
      "input cloud's coordinates.");
  sub->add_option("model", args->model, "Model file (.qsm)")->required()->check(CLI::ExistingFile);
  sub->add_option("-o,--output", args->output, "Output mesh (.ply, .off, .obj)")->required();
  sub->add_option("--resolution", args->options.resolution,
                  "Grid cells along the model's longest axis, the same spacing on every axis "
                  "(--no-blend: each leaf gets that spacing, at least 2 cells per axis)")
      ->capture_default_str()
      ->check(CLI::Range(1, 65536));
  sub->add_option("--error", args->error,
                  "Error level to cut the hierarchy at, a fraction of the bounding-box diagonal "
                  "(default: the model's own)")
      ->check(non_negative_number());
  sub->add_flag(
      "--no-blend", args->no_blend,
      "Each leaf's quadric clipped to its box (the unblended surface; open where neighbours "
      "disagree)");
  sub->add_option("--blend-margin", args->options.blend_margin,
                  "Width of the bands where neighbouring cells blend, as a fraction of the cells' "
                  "extents, in (0, 0.5): wider is smoother, narrower faster")
      ->capture_default_str()
      ->check(blend_margin_fraction());
  sub->add_option("--crease-angle", args->options.crease_angle,
                  "Sharp creases: a grid cube near a sharp-feature cell whose surface normals "
                  "spread by more than this many degrees gets a vertex on its crease or corner, "
                  "and the crease a chain of edges; 0 cuts creases as plain marching does")
      ->capture_default_str()
      ->check(finite_number_where("degrees in [0, 90)", [](double v) { return v >= 0 && v < 90; }));
  sub->add_flag("--stats", args->stats,
                "Report the mesh's boundary, non-manifold and inconsistently oriented edges");
  sub->callback([args] { run_mesh(*args); });
}

}  // namespace quadrics::cli
