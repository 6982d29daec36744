// quadrics distance MESH REFERENCE: how far a mesh (typically `quadrics mesh` output) lies from
// the ground truth, both ways, as fractions of the reference's bounding-box diagonal.
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "commands.hpp"
#include "io/triangle_mesh.hpp"
#include "mesh/mesh_distance.hpp"
#include "mesh/sampler.hpp"
#include "util/error.hpp"
#include "util/memory.hpp"

namespace quadrics::cli {
namespace {

struct DistanceArgs {
  std::string mesh, reference;
  std::size_t samples = 200000;
  std::uint64_t seed = 1;
};

// Distances from area-uniform samples on `from` to the nearest point of `to`'s surface. Both
// directions are needed: a mesh missing a part is close to the reference one way only.
mesh::DistanceSummary one_way(const io::TriangleMesh& from, const std::string& from_name,
                              const mesh::MeshDistance& to, const DistanceArgs& args) {
  const io::PointCloud samples = naming_file(from_name, [&] {
    return mesh::sample_mesh(from, {args.samples, 0.0, args.seed});
  });
  return summarize_distances(to, samples.x, samples.y, samples.z);
}

// One mesh's samples at a time: a point cloud with normals (24 bytes) and the distances.
constexpr double kBytesPerSample = 32;

void run(const DistanceArgs& args) {
  util::check_fits_in_memory("--samples", double(args.samples), kBytesPerSample, "samples");
  const io::TriangleMesh mesh = io::read_mesh(args.mesh);
  const io::TriangleMesh reference = io::read_mesh(args.reference);
  const mesh::MeshDistance to_mesh =
      naming_file(args.mesh, [&] { return mesh::MeshDistance(mesh); });
  const mesh::MeshDistance to_reference =
      naming_file(args.reference, [&] { return mesh::MeshDistance(reference); });
  const double diagonal = mesh::vertex_box_diagonal(reference);
  const mesh::DistanceSummary forward = one_way(mesh, args.mesh, to_reference, args);
  const mesh::DistanceSummary backward = one_way(reference, args.reference, to_mesh, args);
  std::printf("samples per mesh:      %zu\n", args.samples);
  std::printf("reference diagonal:    %.6g\n", diagonal);
  std::printf("mesh -> reference:     mean %.3e  max %.3e  (of the diagonal)\n",
              forward.mean / diagonal, forward.max / diagonal);
  std::printf("reference -> mesh:     mean %.3e  max %.3e  (of the diagonal)\n",
              backward.mean / diagonal, backward.max / diagonal);
  std::printf("chamfer mean:          %.3e\n", 0.5 * (forward.mean + backward.mean) / diagonal);
  std::printf("hausdorff:             %.3e\n", std::max(forward.max, backward.max) / diagonal);
}

}  // namespace

void add_distance_command(CLI::App& app) {
  auto args = std::make_shared<DistanceArgs>();
  auto* cmd = app.add_subcommand(
      "distance",
      "Accuracy of MESH against a ground-truth REFERENCE mesh: Chamfer mean and Hausdorff "
      "distance from area-uniform samples on each, exact point-to-triangle distances, both "
      "relative to the reference's bounding-box diagonal");
  cmd->add_option("mesh", args->mesh, "Mesh to evaluate (OFF, PLY, OBJ)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("reference", args->reference, "Ground-truth mesh (OFF, PLY, OBJ)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--samples", args->samples, "Samples on each mesh")
      ->capture_default_str()
      ->check(positive_count());
  cmd->add_option("--seed", args->seed, "Sampling seed")->capture_default_str();
  cmd->callback([args] { run(*args); });
}

}  // namespace quadrics::cli
