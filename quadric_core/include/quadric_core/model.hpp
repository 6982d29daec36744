#pragma once
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "quadric_core/clipped_quadric.hpp"
#include "quadric_core/model_transform.hpp"

namespace quadrics::core {

enum class WeightKernel : std::uint32_t { BSpline = 0, Gaussian = 1, Linear = 2, Epanechnikov = 3 };
enum class SplitRule : std::uint32_t {
  Median = 0 /* spatial median of the longest axis */,
  PointMedian = 1 /* median of the points' coordinate */
};
// Whether a value read or given is one of the enumerators (the last one is the bound).
constexpr bool is_known(WeightKernel k) {
  return std::uint32_t(k) <= std::uint32_t(WeightKernel::Epanechnikov);
}
constexpr bool is_known(SplitRule r) {
  return std::uint32_t(r) <= std::uint32_t(SplitRule::PointMedian);
}

// MPU's support radius (of the cell's diagonal): the default on a noisy cloud, and what an unset
// ReconstructOptions::alpha is stored as.
inline constexpr double kMpuAlpha = 0.75;

// The options a model was reconstructed with, stored in the file.
struct ReconstructOptions {
  // Fraction of the cloud's bounding-box diagonal. 0.0003 (README, "Defaults"): bunny 1M
  // Chamfer 2.2e-4 -> 6.5e-5 of the diagonal against 0.001, for 1.6x the time and 2.8x the size.
  double error = 0.0003;
  std::uint32_t max_depth = 30;  // 1/1024 of the root per axis: depth rarely limits --error
  std::uint32_t min_points = 15;
  // Support radius as a multiple of the cell's diagonal. Unset: 0.55 on a clean cloud,
  // kMpuAlpha on a noisy one (reconstruct.cpp, kCleanAlpha, kCleanSupportNoise); a
  // reconstructed model holds the alpha it used (an unset one is stored as kMpuAlpha).
  std::optional<double> alpha;
  // Degrees: normals of a support more than this apart, in tight groups, make an edge or corner
  // function (reconstruct/features.hpp); 0 turns sharp features off. Not stored in the .qsm.
  double sharp_angle = 30;
  // The noise floor's level (reconstruct.cpp: a node whose points sit at the noise stops
  // splitting), as a fraction of the diagonal: unset, it is estimated from the cloud; 0 turns
  // the floor off (a clean scan fitted below its fine detail, which the estimate takes for
  // noise). Not stored in the .qsm.
  std::optional<double> noise;
  // Unset: Epanechnikov on a cloud whose noise is above the error, the B-spline otherwise
  // (reconstruct.cpp, kFlatKernelFraction); a reconstructed model holds the kernel it used.
  std::optional<WeightKernel> kernel;
  SplitRule split = SplitRule::Median;
};

// Counts per kind of a cut (the thesis's tables 5.2-5.5).
struct CutCounts {
  std::size_t general = 0;
  std::size_t bivariate = 0;
  std::size_t edge = 0;    // sharp-feature cells of two sheets
  std::size_t corner = 0;  // of three or four
  std::size_t total() const { return general + bivariate + edge + corner; }
  void add(CellKind kind) {
    switch (kind) {
      case CellKind::General:
        ++general;
        break;
      case CellKind::Edge:
        ++edge;
        break;
      case CellKind::Corner:
        ++corner;
        break;
      default:
        ++bivariate;
    }
  }
};

// A reconstructed model: the whole kD-tree, every node with its fit. Each clipped quadric is
// stored once, in its node; the cells a consumer traces are cut from the tree by cells().
struct Model {
  ModelTransform transform;
  // Diagonal of the cloud's bounding box in normalized units: error fraction * diagonal is an
  // absolute error in the normalized frame.
  double diagonal = 1.0;
  std::uint64_t point_count = 0;
  ReconstructOptions options;
  std::vector<TreeNode> nodes;  // nodes[0] is the root, depth-first order

  // The cells of the tree cut at an error level (a fraction of the diagonal): descend from the
  // root and stop at the first node whose error meets the level, or at a leaf; empty nodes are
  // skipped. Without a level, the finest cut: every non-empty leaf. Depth-first order, first
  // child first (the primID order of every consumer). Throws std::runtime_error on a
  // malformed tree (hand-built models; loaded ones are validated).
  std::vector<LeafCell> cells(std::optional<double> error_fraction = std::nullopt) const;
  CutCounts counts(std::optional<double> error_fraction = std::nullopt) const;
  // The leaves without a fit that the same cut passes (node index and box, in cut order): with
  // cells() they tile the root box.
  std::vector<std::pair<std::uint32_t, Box3>> empty_leaves(
      std::optional<double> error_fraction = std::nullopt) const;
  const Box3& root_box() const { return nodes.front().surface.box; }
};

// Binary .qsm I/O. Throws std::runtime_error naming the file and the problem:
//   "<name>: not a .qsm model: ...", "<name>: unsupported version: ...",
//   "<name>: truncated: ...", "<name>: corrupt: ..." (load), "<name>: cannot save: ..." (save
//   refuses a model that would not load back: non-finite values, bad tree shape, ...).
// save_model writes a sibling "<path>.tmp" and renames it over `path`.
void save_model(const std::filesystem::path& path, const Model& model);
Model load_model(const std::filesystem::path& path);
// Parses and validates an in-memory file image; `name` appears in error messages.
// `verify_checksum = false` is for the fuzzer only (so mutations reach the field checks).
Model parse_model(std::span<const std::byte> bytes, const std::string& name,
                  bool verify_checksum = true);
// The file image save_model writes (validated the same way).
std::vector<std::byte> serialize_model(const Model& model, const std::string& name);

// The .qsm layout, version 2 (version 1, which has no sharp-feature cells, still reads).
// Every value little-endian; doubles are IEEE-754 binary64, written
// field by field (no struct dumps, so no padding or ABI dependence).
//   header (120 bytes)
//     char[4] magic "QSM\0" | u32 version (2) | u32 header_size (120) | u32 node_record_size
//     (192) | u32 leaf_record_size (168) | u64 node_count | u64 leaf_count |
//     f64 scale | f64 offset[3] (input = normalized * scale + offset) | f64 diagonal |
//     u64 point_count | f64 error | u32 max_depth | u32 min_points | f64 alpha |
//     u32 kernel (0 bspline, 1 gaussian, 2 linear) | u32 split (0 median, 1 point median) |
//     u32 sheet_record_count (version 1: reserved, 0)
//   node_count node records (192 bytes each; nodes[0] is the root)
//     f64 box_lo[3] | f64 box_hi[3] | f64 frame_center[3] | f64 inv_scale | f64 coef[10] |
//     u32 kind (0 empty, 1 bivariate, 2 general, 4 edge, 5 corner) | u32 point_count |
//     f64 error | u32 first_child (0 = leaf; children are first_child and first_child + 1) |
//     u8 split_axis | u8 depth | u16 reserved | f64 split
//     (an edge or corner node's coef is its sheet 0)
//   leaf_count leaf records (168 bytes each: the non-empty leaves of the full tree, in
//   Model::cells() order; each repeats its node's fields, and loading checks that it does)
//     f64 box_lo[3] | f64 box_hi[3] | f64 frame_center[3] | f64 inv_scale | f64 coef[10] |
//     u32 kind | u32 node (index of the tree node it comes from)
//   sheet_record_count sheet records (248 bytes each, one per edge or corner node, in
//   increasing node order): the node's further sheets
//     u32 node | u8 sheet_count (2..4) | u8 outer op | u8 inner op (0 max, 1 min) |
//     u8 reserved (0) | f64 coef[3][10] (sheets 1..3; zeros past sheet_count - 1)
//   u32 CRC-32 (IEEE, as zlib's crc32) of every preceding byte
namespace qsm_format {
inline constexpr char kMagic[4] = {'Q', 'S', 'M', '\0'};
inline constexpr std::uint32_t kVersion = 2;
inline constexpr std::uint32_t kHeaderSize = 120;
inline constexpr std::uint32_t kNodeRecordSize = 192;
inline constexpr std::uint32_t kLeafRecordSize = 168;
inline constexpr std::uint32_t kSheetRecordSize = 248;
inline constexpr std::uint32_t kTrailerSize = 4;
}  // namespace qsm_format

}  // namespace quadrics::core
