// quadrics normals CLOUD -o OUT: oriented normals for a cloud without them (PCA over the k
// nearest neighbours, then MST propagation or a sensor position), written with the points.
#include <tbb/global_control.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "commands.hpp"
#include "io/cloud_io.hpp"
#include "reconstruct/normals.hpp"
#include "util/error.hpp"

namespace quadrics::cli {
namespace {

struct NormalsArgs {
  std::string cloud;
  std::string output;
  std::size_t k = 16;
  std::vector<double> sensor;  // empty, or X Y Z
  std::size_t threads = 0;
  bool stats = false;
};

void print_stats(const reconstruction::NormalReport& r, double read_seconds, double write_seconds) {
  std::printf(
      "normals stats: read %.2f s, index + k-NN graph %.2f s, PCA %.2f s, orientation %.2f s, "
      "quality %.2f s, write %.2f s; peak memory %.1f MB\n",
      read_seconds, r.seconds_index, r.seconds_estimate, r.seconds_orient, r.seconds_quality,
      write_seconds, double(r.peak_memory_bytes) / (1024.0 * 1024.0));
  std::printf(
      "normals stats: k %zu, components %zu, widened neighbourhoods %zu, degenerate %zu, "
      "disagreeing %zu (%.4f%%)\n",
      r.k, r.components, r.widened, r.degenerate, r.disagreeing, 100.0 * r.disagreement_fraction());
}

void run_normals(const NormalsArgs& args) {
  using Clock = std::chrono::steady_clock;
  std::optional<tbb::global_control> limit;
  if (args.threads > 0) limit.emplace(tbb::global_control::max_allowed_parallelism, args.threads);
  const auto start = Clock::now();
  io::PointCloud cloud = io::read_cloud(args.cloud);
  const auto read = Clock::now();
  reconstruction::NormalOptions options;
  options.k = args.k;
  if (!args.sensor.empty())
    options.orient_toward = {args.sensor[0], args.sensor[1], args.sensor[2]};
  reconstruction::NormalReport report;
  naming_file(args.cloud, [&] { estimate_normals(cloud, options, &report); });
  const auto estimated = Clock::now();
  write_cloud(args.output, cloud);
  const auto written = Clock::now();
  const auto seconds = [](auto a, auto b) { return std::chrono::duration<double>(b - a).count(); };
  if (report.degenerate > 0)
    std::fprintf(stderr,
                 "quadrics: warning: %zu points have no surface around them even among %zu "
                 "neighbours (collinear or coincident points): they got a fallback normal\n",
                 report.degenerate, 8 * report.k);
  std::printf(
      "normals: %zu points, k %zu, %s, %.4f%% disagree with their neighbours, %.2f s -> %s\n",
      report.points, report.k,
      options.orient_toward ? "oriented toward the sensor"
                            : (std::to_string(report.components) +
                               (report.components == 1 ? " component" : " components"))
                                  .c_str(),
      100.0 * report.disagreement_fraction(), seconds(read, estimated), args.output.c_str());
  if (args.stats) print_stats(report, seconds(start, read), seconds(estimated, written));
}

}  // namespace

void add_normals_command(CLI::App& app) {
  auto args = std::make_shared<NormalsArgs>();
  CLI::App* sub = app.add_subcommand(
      "normals",
      "Estimate oriented normals for a point cloud (existing normals are replaced): PCA over the "
      "k nearest neighbours, then a consistent orientation propagated over a minimum spanning "
      "tree of the neighbour graph (Hoppe 1992), each connected part seeded at its highest "
      "point with the normal up; or, with --orient-toward, each normal turned to face a sensor. "
      "Deterministic whatever the thread count.");
  sub->add_option("cloud", args->cloud, "Input cloud (.ply, .xyz, .off); normals optional")
      ->required();
  sub->add_option("-o,--output", args->output,
                  "Output cloud: .ply (binary little endian, x y z nx ny nz float) or .xyz")
      ->required();
  sub->add_option("-k,--k", args->k, "Neighbours per point, the point itself included")
      ->capture_default_str()
      ->check(CLI::Range(std::size_t{3}, std::size_t{1024}));
  sub->add_option("--orient-toward", args->sensor,
                  "X,Y,Z: turn every normal toward this sensor position (single-view scans) "
                  "instead of propagating an orientation")
      ->delimiter(',')
      ->expected(3)
      ->check(finite_number());
  sub->add_option("--threads", args->threads, "Worker threads (0 = all cores)")
      ->capture_default_str()
      ->check(thread_count());
  sub->add_flag("--stats", args->stats, "Print timings, peak memory and neighbourhood counts");
  sub->callback([args] { run_normals(*args); });
}

}  // namespace quadrics::cli
