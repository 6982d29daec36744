#pragma once
#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

#include "quadric_core/leaf_cell.hpp"
#include "quadric_core/tree_node.hpp"

namespace quadrics {

// Normalized -> input coordinates: input = normalized * scale + offset (uniform scale, so ray
// parameters t are the same in both frames).
struct ModelTransform {
  double scale = 1.0;
  std::array<double, 3> offset{0, 0, 0};
};

enum class WeightKernel : std::uint32_t { BSpline = 0, Gaussian = 1, Linear = 2 };
enum class SplitRule : std::uint32_t { Median = 0 /* spatial median of the longest axis */,
                                       PointMedian = 1 /* median of the points' coordinate */ };

// The options a model was reconstructed with, stored in the file.
struct ReconstructOptions {
  double error = 0.001;  // fraction of the cloud's bounding-box diagonal
  std::uint32_t max_depth = 18;
  std::uint32_t min_points = 15;
  double alpha = 0.75;
  WeightKernel kernel = WeightKernel::BSpline;
  SplitRule split = SplitRule::Median;
};

struct Model {
  ModelTransform transform;
  // Diagonal of the cloud's bounding box in normalized units: error fraction * diagonal is an
  // absolute error in the normalized frame.
  double diagonal = 1.0;
  std::uint64_t point_count = 0;
  ReconstructOptions options;
  std::vector<TreeNode> nodes;   // nodes[0] is the root
  std::vector<LeafCell> leaves;  // non-empty leaves of the full tree
};

// Leaves of the tree cut at an error level (fraction of the diagonal): descend from the root and
// stop at the first node whose error meets the level, or at a leaf. Empty nodes are skipped.
std::vector<LeafCell> cut_leaves(const Model& model, double error_fraction);

// Counts per kind of a cut (the thesis's tables 5.2-5.5).
struct CutCounts {
  std::size_t general = 0;
  std::size_t bivariate = 0;
  std::size_t total() const { return general + bivariate; }
};
CutCounts count_cut(const Model& model, double error_fraction);

// Binary .qsm I/O. Throws std::runtime_error naming the file and the problem.
void save_model(const std::filesystem::path& path, const Model& model);
Model load_model(const std::filesystem::path& path);
// Parses and validates an in-memory file image; `name` appears in error messages.
Model parse_model(std::span<const std::byte> bytes, const std::string& name);

}  // namespace quadrics
