// Cutting the stored hierarchy at an error level (thesis 5.1-5.4: one tree, every threshold).
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "quadric_core/model.hpp"
#include "util/error.hpp"

namespace quadrics::core {
namespace {

// Visits, depth first and children in order, the nodes of the cut: the first node on each
// root-to-leaf path whose fit meets the level, or the leaf. A node without a fit (kind Empty)
// never stops the descent: an empty leaf holds no surface and is skipped, an inner node without
// a fit (a failed fit with points below it) is replaced by its children.
template <typename Visit, typename VisitEmpty>
void visit_cut(const Model& model, std::optional<double> error_fraction, Visit&& visit,
               VisitEmpty&& visit_empty) {
  if (model.nodes.empty()) return;
  if (error_fraction && !(*error_fraction >= 0 && std::isfinite(*error_fraction)))
    throw std::runtime_error("error level must be a finite number >= 0, got " +
                             std::to_string(*error_fraction));
  // Without a level no inner node stops the descent: the finest cut.
  const double level =
      error_fraction ? *error_fraction * model.diagonal : -std::numeric_limits<double>::infinity();
  std::vector<std::uint32_t> stack{0};
  while (!stack.empty()) {
    const std::uint32_t i = stack.back();
    stack.pop_back();
    const TreeNode& node = model.nodes[i];
    if (node.has_fit() && (node.is_leaf() || node.error <= level)) {
      visit(i, node);
      continue;
    }
    if (node.is_leaf()) {
      visit_empty(i, node);
      continue;
    }
    // Models from load_model are validated; guard hand-built ones against looping.
    if (node.first_child <= i || std::size_t(node.first_child) + 1 >= model.nodes.size())
      quadrics::fail("cut", "malformed tree: node " + std::to_string(i) + " has child index " +
                                std::to_string(node.first_child));
    // Second child first on the stack so the first child is visited first.
    stack.push_back(node.first_child + 1);
    stack.push_back(node.first_child);
  }
}

}  // namespace

std::vector<LeafCell> Model::cells(std::optional<double> error_fraction) const {
  std::vector<LeafCell> cells;
  visit_cut(
      *this, error_fraction,
      [&](std::uint32_t i, const TreeNode& node) {
        cells.push_back({node.surface, i});
      },
      [](std::uint32_t, const TreeNode&) {});
  return cells;
}

std::vector<std::pair<std::uint32_t, Box3>> Model::empty_leaves(
    std::optional<double> error_fraction) const {
  std::vector<std::pair<std::uint32_t, Box3>> leaves;
  visit_cut(
      *this, error_fraction, [](std::uint32_t, const TreeNode&) {},
      [&](std::uint32_t i, const TreeNode& node) {
        leaves.push_back({i, node.box()});
      });
  return leaves;
}

CutCounts Model::counts(std::optional<double> error_fraction) const {
  CutCounts counts;
  visit_cut(
      *this, error_fraction,
      [&](std::uint32_t, const TreeNode& node) { counts.add(node.surface.kind); },
      [](std::uint32_t, const TreeNode&) {});
  return counts;
}

}  // namespace quadrics::core
