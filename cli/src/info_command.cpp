// quadrics info model.qsm [--levels ...]: the file's header and the thesis's tables 5.2-5.5
// (general, bivariate and total functions per error level), cut from the stored hierarchy.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "commands.hpp"
#include "quadric_core/blend_statistics.hpp"
#include "quadric_core/cell_set.hpp"
#include "quadric_core/model.hpp"
#include "util/error.hpp"

namespace quadrics::cli {
namespace {

// The thesis's levels (table 5.2); the model's own error is added to them.
constexpr double kThesisLevels[] = {0.3, 0.2, 0.1, 0.05, 0.025, 0.013, 0.005, 0.003, 0.001};

struct InfoArgs {
  std::string model;
  std::vector<double> levels;
  bool blend = false;
  double blend_margin = core::Blend::kMarginFraction;
};

const char* kernel_name(core::WeightKernel k) {
  switch (k) {
    case core::WeightKernel::BSpline:
      return "bspline";
    case core::WeightKernel::Gaussian:
      return "gaussian";
    case core::WeightKernel::Linear:
      return "linear";
    case core::WeightKernel::Epanechnikov:
      return "epanechnikov";
  }
  return "unknown";
}
const char* split_name(core::SplitRule s) {
  switch (s) {
    case core::SplitRule::Median:
      return "median";
    case core::SplitRule::PointMedian:
      return "point-median";
  }
  return "unknown";
}

// The full tree's leaves: how deep the tree went, how many leaves are empty, and how many are
// still over --error (stopped by --max-depth or by having too few points to split).
struct TreeSummary {
  std::size_t leaves = 0, empty_leaves = 0, depth = 0, over_error = 0;
  double max_leaf_error = 0;  // fraction of the diagonal
};

TreeSummary summarize(const core::Model& m) {
  TreeSummary s;
  const double eps = m.options.error * m.diagonal;
  for (const core::TreeNode& n : m.nodes) {
    s.depth = std::max<std::size_t>(s.depth, n.depth);
    if (!n.is_leaf()) continue;
    ++s.leaves;
    if (!n.has_fit()) {
      ++s.empty_leaves;
      continue;
    }
    s.max_leaf_error = std::max(s.max_leaf_error, n.error / m.diagonal);
    s.over_error += n.error > eps;
  }
  return s;
}

// The levels to tabulate, coarsest first, each once (the model's own may be a thesis level).
std::vector<double> levels_for(const InfoArgs& args, const core::Model& m) {
  std::vector<double> levels = args.levels;
  if (levels.empty()) {
    levels.assign(std::begin(kThesisLevels), std::end(kThesisLevels));
    levels.push_back(m.options.error);
  }
  for (double l : levels)
    if (!std::isfinite(l) || l < 0)
      fail("info", "--levels must be finite fractions >= 0, got " + std::to_string(l));
  std::sort(levels.begin(), levels.end(), std::greater<>());
  levels.erase(std::unique(levels.begin(), levels.end()), levels.end());
  return levels;
}

// The version field of a .qsm file that loaded (so its header is there).
unsigned file_version(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  unsigned char b[8] = {};
  in.read(reinterpret_cast<char*>(b), 8);
  return unsigned(b[4]) | unsigned(b[5]) << 8 | unsigned(b[6]) << 16 | unsigned(b[7]) << 24;
}

// The blend of the model's cut (--blend): its regions by counting cells and by the degree of
// the search's polynomial, and how far the fitted neighbours disagree at their shared faces.
void print_blend(const core::Model& m, double margin) {
  const auto set = core::CellSet::cut(m, std::nullopt, true, margin);
  const core::RegionStatistics r = core::region_statistics(*set->blend(), set->cells());
  std::size_t fillers = 0;
  for (const core::LeafCell& c : set->cells()) fillers += c.surface.kind == core::CellKind::Filler;
  std::printf("\nblend       margin %g: %zu searched regions over %zu cells (%zu fillers)\n",
              margin, r.regions, set->size(), fillers);
  std::printf("  regions by counting cells:");
  double weighted = 0;
  for (std::size_t n = 0; n < r.by_weighers.size(); ++n) {
    if (r.by_weighers[n] != 0) std::printf(" %zu: %zu", n, r.by_weighers[n]);
    weighted += double(n) * double(r.by_weighers[n]);
  }
  std::printf(" (mean %.2f)\n", r.regions ? weighted / double(r.regions) : 0.0);
  std::printf("  regions by degree of g along a ray:");
  for (std::size_t i = 0; i < r.by_degree.size(); ++i)
    std::printf(" %zu: %zu", 2 + 3 * i, r.by_degree[i]);
  std::printf("\n");
  const core::FaceDisagreement d = core::face_disagreement(set->cells());
  constexpr double kQuantiles[] = {0.1, 0.25, 0.5, 0.75, 0.9, 0.99};
  std::printf("faces       %zu fitted neighbour pairs where the surface crosses their face",
              d.angles_deg.size());
  if (d.angles_deg.empty()) {
    std::printf("\n");
    return;
  }
  std::printf("; quantiles 10/25/50/75/90/99 %%:\n  largest angle between their gradients (deg):");
  for (const double q : kQuantiles) std::printf(" %.2f", core::quantile(d.angles_deg, q));
  std::printf("\n  largest step between their values (of the narrower extent):");
  for (const double q : kQuantiles) std::printf(" %.4f", core::quantile(d.steps, q));
  std::printf("\n");
}

// The header, then one table row per level, each a cut of the stored tree (Model::counts), so
// every level comes from this one file without refitting.
void run_info(const InfoArgs& args) {
  const core::Model m = core::load_model(args.model);
  const auto bytes = std::filesystem::file_size(args.model);
  const TreeSummary s = summarize(m);
  const core::CutCounts full = m.counts();
  warn_if_no_surface(m, m.options.error, args.model);
  const core::ReconstructOptions& o = m.options;
  std::printf("%s: .qsm format version %u, %ju bytes\n", args.model.c_str(),
              file_version(args.model), std::uintmax_t(bytes));
  std::printf("points      %ju\n", std::uintmax_t(m.point_count));
  std::printf("nodes       %zu (depth reached %zu, %zu leaves of which %zu empty)\n",
              m.nodes.size(), s.depth, s.leaves, s.empty_leaves);
  std::printf("functions   %zu (%zu general, %zu bivariate, %zu edge, %zu corner)\n", full.total(),
              full.general, full.bivariate, full.edge, full.corner);
  std::printf(
      "options     --error %g --max-depth %u --min-points %u --alpha %g --kernel %s "
      "--split %s\n",
      o.error, o.max_depth, o.min_points, o.alpha.value_or(core::kMpuAlpha),
      kernel_name(o.kernel.value_or(core::WeightKernel::BSpline)), split_name(o.split));
  std::printf("transform   input = normalized * %.17g + (%.17g, %.17g, %.17g)\n",
              m.transform.scale(), m.transform.offset()[0], m.transform.offset()[1],
              m.transform.offset()[2]);
  std::printf("diagonal    %.17g normalized units (%.6g input units)\n", m.diagonal,
              m.diagonal * m.transform.scale());
  std::printf(
      "leaf error  max %.4g of the diagonal; %zu leaves over --error %g (depth or point "
      "limit)\n\n",
      s.max_leaf_error, s.over_error, o.error);

  std::printf(
      "| error | general | bivariate | edge | corner | total functions |\n"
      "|---|---|---|---|---|---|\n");
  bool finer = false;
  for (double level : levels_for(args, m)) {
    const core::CutCounts c = m.counts(level);
    const bool own = level == o.error;
    finer |= level < o.error;
    std::printf("| %g%s | %zu | %zu | %zu | %zu | %zu |\n", level, own ? " (model)" : "", c.general,
                c.bivariate, c.edge, c.corner, c.total());
  }
  if (finer)
    std::printf(
        "\nLevels below the model's --error %g cannot refine it: they cut the full "
        "tree.\n",
        o.error);
  if (args.blend) print_blend(m, args.blend_margin);
}

}  // namespace

void add_info_command(CLI::App& app) {
  auto args = std::make_shared<InfoArgs>();
  CLI::App* sub = app.add_subcommand(
      "info",
      "Print a model's header (points, nodes, options, transform) and, by cutting its stored "
      "hierarchy, the number of general, bivariate and total functions per error level (the "
      "thesis's tables 5.2-5.5).");
  sub->add_option("model", args->model, "Model file (.qsm)")->required()->check(CLI::ExistingFile);
  sub->add_option("--levels", args->levels,
                  "Comma-separated error levels, fractions of the bounding-box diagonal "
                  "(default: 0.3,0.2,0.1,0.05,0.025,0.013,0.005,0.003,0.001 and the model's "
                  "own --error)")
      ->delimiter(',')
      ->check(non_negative_number());
  sub->add_flag("--blend", args->blend,
                "Also describe the blend of the model's cut: its searched regions by the number "
                "of cells weighing and by the degree of the polynomial solved there, and the "
                "angles and steps between fitted neighbours at their shared faces");
  sub->add_option("--blend-margin", args->blend_margin,
                  "The blend's margin fraction for --blend, in (0, 0.5)")
      ->capture_default_str()
      ->check(blend_margin_fraction());
  sub->callback([args] { run_info(*args); });
}

}  // namespace quadrics::cli
