// quadrics sample MESH -n N -o OUT: an oriented point cloud sampled on a triangle mesh (the
// ground truth the rest of the pipeline is measured against).
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "commands.hpp"
#include "io/cloud_io.hpp"
#include "io/triangle_mesh.hpp"
#include "mesh/sampler.hpp"
#include "util/error.hpp"
#include "util/text.hpp"

namespace quadrics::cli {
namespace {

struct SampleArgs {
  std::string mesh;
  std::string output;
  std::size_t count = 0;
  double noise = 0;
  double outliers = 0;
  std::uint64_t seed = 1;
};

// Checked before any work so a typo does not cost a long sampling run (the options' values are
// checked by their validators).
void check_args(const SampleArgs& args) {
  if (args.count == 0) fail("sample", "-n/--count must be positive");
  const std::string ext = util::lower_extension(args.output);
  if (ext != ".ply" && ext != ".xyz" && ext != ".txt")
    fail(args.output, "unknown point-cloud output format (expected .ply, .xyz or .txt)");
}

void run_sample(const SampleArgs& args) {
  check_args(args);
  const auto start = std::chrono::steady_clock::now();
  const io::TriangleMesh mesh = io::read_mesh(args.mesh);
  mesh::SampleOptions options;
  options.count = args.count;
  options.noise = args.noise;
  options.outliers = args.outliers;
  options.seed = args.seed;
  mesh::SampleStats stats;
  const io::PointCloud cloud =
      naming_file(args.mesh, [&] { return sample_mesh(mesh, options, &stats); });
  write_cloud(args.output, cloud);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf(
      "sample: %zu points from %s (%zu triangles, %zu degenerate skipped, area %.6g, diagonal "
      "%.6g), noise %g (sigma %.3g), %zu outliers, seed %llu -> %s in %.2f s\n",
      cloud.size(), std::filesystem::path(args.mesh).filename().c_str(), mesh.triangles.size(),
      stats.degenerate_triangles, stats.area, stats.diagonal, args.noise,
      args.noise * stats.diagonal, cloud.size() - args.count,
      static_cast<unsigned long long>(args.seed), args.output.c_str(), seconds);
}

}  // namespace

void add_sample_command(CLI::App& app) {
  auto args = std::make_shared<SampleArgs>();
  CLI::App* sub = app.add_subcommand(
      "sample",
      "Sample an oriented point cloud on a triangle mesh (OFF, PLY, OBJ): area-uniform points "
      "with their exact face normals, optionally displaced along the normal by Gaussian noise. "
      "Deterministic for a seed, whatever the thread count.");
  sub->add_option("mesh", args->mesh, "Input triangle mesh (.off, .ply, .obj)")->required();
  sub->add_option("-n,--count", args->count, "Number of points (> 0)")
      ->required()
      ->check(positive_count());
  sub->add_option("--noise", args->noise,
                  "Gaussian noise sigma as a fraction of the mesh's bounding-box diagonal, "
                  "applied along each point's normal")
      ->default_val(0.0)
      ->check(non_negative_number());
  sub->add_option("--outliers", args->outliers,
                  "Also add this fraction of --count points uniform in the mesh's bounding box, "
                  "with random normals (to test --remove-outliers)")
      ->default_val(0.0)
      ->check(non_negative_number());
  sub->add_option("--seed", args->seed, "Random seed")->default_val(1);
  sub->add_option(
         "-o,--output", args->output,
         "Output cloud: .ply (binary little endian, float x y z nx ny nz) or .xyz/.txt (text)")
      ->required();
  sub->callback([args] { run_sample(*args); });
}

}  // namespace quadrics::cli
