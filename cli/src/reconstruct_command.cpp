// quadrics reconstruct CLOUD -o MODEL.qsm: the adaptive kD-tree of clipped quadrics fitted to an
// oriented cloud (normals are estimated first when the cloud has none).
#include <tbb/global_control.h>
#include <tbb/info.h>

#include <chrono>
#include <cstdio>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "commands.hpp"
#include "io/cloud_io.hpp"
#include "quadric_core/model.hpp"
#include "reconstruct/normals.hpp"
#include "reconstruct/outliers.hpp"
#include "reconstruct/reconstruct.hpp"
#include "util/error.hpp"

namespace quadrics::cli {
namespace {

struct ReconstructArgs {
  std::string cloud;
  std::string output;
  core::ReconstructOptions options;
  std::size_t threads = 0;
  bool stats = false;
  bool progress = true;
  bool estimate_normals = false;
  bool remove_outliers = false;
};

// --stats: the thesis's table row (tables 5.2-5.5), then the tree's own figures.
void print_stats(const ReconstructArgs& args, const reconstruction::ReconstructStats& s,
                 double total_seconds) {
  std::printf(
      "| error | general | bivariate | edge | corner | total functions | reconstruct s |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  std::printf("| %g | %zu | %zu | %zu | %zu | %zu | %.2f |\n", args.options.error, s.general,
              s.bivariate, s.edge, s.corner, s.leaves, s.seconds);
  std::printf(
      "points %zu, depth reached %zu (max %u), nodes %zu, empty leaves %zu, leaves at max depth "
      "over the error %zu, leaves of under 8 points at the point spacing over the error %zu, fits "
      "rejected for a surface "
      "away from the points %zu, %s noise %.3g of the diagonal, leaves stopped at the "
      "noise floor %zu, max leaf error %.3g of the diagonal, peak memory %.1f MB, total with "
      "I/O %.2f s\n",
      s.points, s.depth_reached, args.options.max_depth, s.nodes, s.empty_leaves,
      s.leaves_at_max_depth, s.leaves_few_points, s.rejected_fits,
      args.options.noise ? "given" : "estimated", s.noise, s.noise_floor_leaves, s.max_leaf_error,
      double(s.peak_memory_bytes) / (1024.0 * 1024.0), total_seconds);
}

// Options are validated before the cloud is read, so a bad option costs no loading. --threads
// caps TBB for the whole command (the output is the same for any count).
void run_reconstruct(const ReconstructArgs& args) {
  const auto start = std::chrono::steady_clock::now();
  reconstruction::validate(args.options);
  std::optional<tbb::global_control> limit;
  if (args.threads > 0) limit.emplace(tbb::global_control::max_allowed_parallelism, args.threads);
  io::CloudReadReport read_report;
  io::PointCloud cloud = read_cloud(args.cloud, &read_report);
  if (read_report.dropped_zero_normals > 0)
    std::fprintf(stderr, "reconstruct: warning: %s: dropped %zu points with zero-length normals\n",
                 args.cloud.c_str(), read_report.dropped_zero_normals);
  if (args.remove_outliers) {
    const reconstruction::OutlierOptions outliers;
    const std::size_t removed = reconstruction::remove_outliers(cloud, outliers);
    std::fprintf(stderr,
                 "reconstruct: removed %zu outliers of %zu points (mean distance to %zu "
                 "neighbours over %gx the 25th percentile)\n",
                 removed, removed + cloud.size(), outliers.neighbours, outliers.ratio);
    if (cloud.empty()) fail(args.cloud, "no points left after removing outliers");
  }
  const bool estimated_normals = args.estimate_normals || !cloud.has_normals();
  if (estimated_normals) {
    reconstruction::NormalReport normals;
    naming_file(args.cloud,
                [&] { estimate_normals(cloud, reconstruction::NormalOptions{}, &normals); });
    std::fprintf(stderr,
                 "reconstruct: estimated normals (k %zu, %zu degenerate neighbourhoods, "
                 "%zu points disagreeing with their neighbours)\n",
                 normals.k, normals.degenerate, normals.disagreeing);
  }
  core::ReconstructOptions options = args.options;
  // The flat kernel a noisy cloud gets by default averages the noise over far points, which
  // pays with exact normals only: on the 0.1 % noisy bunny with estimated normals it gave
  // Chamfer 1.13e-3 against the B-spline's 7.9e-4 (README, "Noisy regime").
  if (estimated_normals && !options.kernel) options.kernel = core::WeightKernel::BSpline;
  reconstruction::ReconstructStats stats;
  const core::Model model = naming_file(
      args.cloud, [&] { return reconstruct(std::move(cloud), options, &stats, args.progress); });
  save_model(args.output, model);
  const double total =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf(
      "reconstruct: %zu points -> %zu functions (%zu general, %zu bivariate, %zu edge, %zu "
      "corner), %zu nodes, %.2f s -> %s\n",
      stats.points, stats.leaves, stats.general, stats.bivariate, stats.edge, stats.corner,
      stats.nodes, stats.seconds, args.output.c_str());
  if (args.stats) print_stats(args, stats, total);
}

}  // namespace

void add_reconstruct_command(CLI::App& app) {
  auto args = std::make_shared<ReconstructArgs>();
  CLI::App* sub = app.add_subcommand(
      "reconstruct",
      "Fit an adaptive kD-tree of clipped quadrics (bivariate and general, MPU-style weighted "
      "least squares) to an oriented point cloud and write the model (.qsm). Every tree node "
      "keeps its fit, so coarser error levels can be cut from the file later (quadrics info).");
  sub->add_option("cloud", args->cloud,
                  "Point cloud (.ply, .xyz, .off); without normals they are estimated as by "
                  "`quadrics normals` (k 16, MST orientation)")
      ->required();
  sub->add_option("-o,--output", args->output, "Output model (.qsm)")->required();
  sub->add_option("--error", args->options.error,
                  "Max Taubin distance of a leaf's points, as a fraction of the cloud's "
                  "bounding-box diagonal")
      ->capture_default_str()
      ->check(non_negative_number());
  sub->add_option("--max-depth", args->options.max_depth, "Maximum kD-tree depth")
      ->capture_default_str()
      ->check(CLI::Range(0, 64));
  sub->add_option("--min-points", args->options.min_points,
                  "Minimum support points of a fit (the support radius grows until reached)")
      ->capture_default_str()
      ->check(positive_count());
  sub->add_option("--alpha", args->options.alpha,
                  "Support radius as a multiple of the cell diagonal (default 0.55 on a clean "
                  "cloud, 0.75 on a noisy one)")
      ->check(positive_number());
  sub->add_option("--sharp-angle", args->options.sharp_angle,
                  "Sharp features: a cell whose support's normals form tight groups more than "
                  "this many degrees apart gets an edge or corner function (max / min of one "
                  "height field per group) where that fits better; 0 turns them off")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 89.999));
  sub->add_flag_callback(
      "--no-sharp", [args] { args->options.sharp_angle = 0; },
      "No sharp features (the same as --sharp-angle 0)");
  sub->add_option("--noise", args->options.noise,
                  "The cloud's noise, as a fraction of the diagonal, for the noise floor (a "
                  "node whose points sit within it of the fit stops splitting): estimated from "
                  "the cloud when not given; 0 turns the floor off")
      ->check(non_negative_number());
  const std::map<std::string, core::WeightKernel> kernels{
      {"bspline", core::WeightKernel::BSpline},
      {"gaussian", core::WeightKernel::Gaussian},
      {"linear", core::WeightKernel::Linear},
      {"epanechnikov", core::WeightKernel::Epanechnikov}};
  sub->add_option("--kernel", args->options.kernel,
                  "Distance-weight kernel: bspline (quadratic B-spline, C1), gaussian, linear, "
                  "epanechnikov (1 - r^2/R^2); default: epanechnikov on a cloud whose noise "
                  "is above --error and whose normals are given (not estimated), bspline "
                  "otherwise")
      ->transform(CLI::CheckedTransformer(kernels, CLI::ignore_case));
  const std::map<std::string, core::SplitRule> splits{
      {"median", core::SplitRule::Median}, {"point-median", core::SplitRule::PointMedian}};
  sub->add_option("--split", args->options.split,
                  "Split rule: median (spatial median of the longest axis, the thesis) or "
                  "point-median (median of the points along the longest axis)")
      ->transform(CLI::CheckedTransformer(splits, CLI::ignore_case))
      ->default_str("median");
  sub->add_option("--threads", args->threads, "Worker threads (0 = all cores)")
      ->capture_default_str()
      ->check(thread_count());
  sub->add_flag("--stats", args->stats,
                "Print the thesis's table row and the tree's statistics (depth, nodes, memory)");
  sub->add_flag("--estimate-normals", args->estimate_normals,
                "Replace the cloud's normals by estimated ones (PCA + MST orientation)");
  sub->add_flag("--remove-outliers", args->remove_outliers,
                "Drop points whose mean distance to their 16 nearest points exceeds 3x the "
                "cloud's 25th percentile of it, before anything else (off by default: README)");
  sub->add_flag("!--no-progress", args->progress, "No progress bar on stderr");
  sub->callback([args] { run_reconstruct(*args); });
}

}  // namespace quadrics::cli
