// The .qsm file (round trip, layout, every corruption class) and cuts of the hierarchy.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "quadric_core/model.hpp"
#include "test_support/analytic_models.hpp"

namespace quadrics {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

core::TreeNode make_node(Box3 box, core::CellKind kind, double error, std::uint8_t depth) {
  core::TreeNode n;
  n.surface.box = box;
  n.surface.kind = kind;
  n.error = error;
  n.depth = depth;
  n.point_count = kind == core::CellKind::Empty ? 0 : 100u >> depth;
  if (kind != core::CellKind::Empty) {
    for (int i = 0; i < 3; ++i) n.surface.frame.center[i] = box.center(i);
    n.surface.frame.inv_scale = 1 / (0.75 * box.diagonal());
    for (int k = 0; k < 10; ++k) n.surface.quadric.c[k] = 0.1 * (k + 1) * (depth + 1);
  }
  return n;
}

void split(core::Model& m, std::uint32_t parent, int axis) {
  core::TreeNode& p = m.nodes[parent];
  p.first_child = std::uint32_t(m.nodes.size());
  p.split_axis = std::uint8_t(axis);
  p.split = p.box().center(axis);
  Box3 lo = p.box(), hi = p.box();
  lo.hi[axis] = p.split;
  hi.lo[axis] = p.split;
  const auto depth = std::uint8_t(p.depth + 1);
  m.nodes.push_back(make_node(lo, core::CellKind::General, 0, depth));
  m.nodes.push_back(make_node(hi, core::CellKind::General, 0, depth));
}

// root (G, 0.5)
//   1 (G, 0.2)                      2 (B, 0.05)
//     3 (B, 0.01)  4 (G, 0.08)        5 (B, 0.004)  6 (empty)
//                    7 (B, .002) 8 (B, .003)
core::Model hand_built() {
  core::Model m;
  m.transform = core::ModelTransform(2.5, {-1, 0.5, 3});
  m.diagonal = 1.0;
  m.point_count = 1234;
  m.options.error = 0.01;
  m.options.max_depth = 3;
  m.options.kernel = core::WeightKernel::Gaussian;
  m.options.split = core::SplitRule::PointMedian;
  m.nodes.push_back(make_node(Box3{{0, 0, 0}, {1, 1, 1}}, core::CellKind::General, 0.5, 0));
  split(m, 0, 0);
  split(m, 1, 1);
  split(m, 2, 2);
  split(m, 4, 0);
  const core::CellKind kinds[] = {
      core::CellKind::General,   core::CellKind::General,   core::CellKind::Bivariate,
      core::CellKind::Bivariate, core::CellKind::General,   core::CellKind::Bivariate,
      core::CellKind::Empty,     core::CellKind::Bivariate, core::CellKind::Bivariate};
  const double errors[] = {0.5, 0.2, 0.05, 0.01, 0.08, 0.004, 0, 0.002, 0.003};
  for (std::size_t i = 0; i < m.nodes.size(); ++i) {
    const core::TreeNode fresh = make_node(m.nodes[i].box(), kinds[i], errors[i], m.nodes[i].depth);
    m.nodes[i].surface.kind = fresh.surface.kind;
    m.nodes[i].error = fresh.error;
    m.nodes[i].surface.frame = fresh.surface.frame;
    m.nodes[i].surface.quadric = fresh.surface.quadric;
    m.nodes[i].point_count = fresh.point_count;
  }
  // The full tree's non-empty leaves, depth first, are nodes 3, 7, 8, 5 (Model::cells()).
  return m;
}

std::vector<std::uint32_t> cut_nodes(const core::Model& m, std::optional<double> level) {
  std::vector<std::uint32_t> out;
  for (const core::LeafCell& c : m.cells(level)) out.push_back(c.node);
  return out;
}

TEST(Cut, StopsAtFirstNodeMeetingTheLevel) {
  const core::Model m = hand_built();
  using V = std::vector<std::uint32_t>;
  EXPECT_EQ(cut_nodes(m, 1.0), V{0});
  EXPECT_EQ(cut_nodes(m, 0.5), V{0});  // <= is inclusive
  EXPECT_EQ(cut_nodes(m, 0.3), (V{1, 2}));
  EXPECT_EQ(cut_nodes(m, 0.1), (V{3, 4, 2}));
  EXPECT_EQ(cut_nodes(m, 0.05), (V{3, 7, 8, 2}));
  EXPECT_EQ(cut_nodes(m, 0.01), (V{3, 7, 8, 5}));          // the empty leaf 6 is skipped
  EXPECT_EQ(cut_nodes(m, 0.0), (V{3, 7, 8, 5}));           // leaves stop the descent
  EXPECT_EQ(cut_nodes(m, std::nullopt), (V{3, 7, 8, 5}));  // no level: the finest cut
  // The diagonal scales the level: errors are absolute, levels are fractions of it.
  core::Model scaled = m;
  scaled.diagonal = 2.0;
  EXPECT_EQ(cut_nodes(scaled, 0.15), (V{1, 2}));

  const core::CutCounts c = m.counts(0.1);
  EXPECT_EQ(c.general, 1u);    // node 4
  EXPECT_EQ(c.bivariate, 2u);  // nodes 3, 2
  EXPECT_EQ(c.total(), 3u);
  EXPECT_EQ(m.counts(0.01).bivariate, 4u);
  EXPECT_EQ(m.counts(0.01).general, 0u);
  EXPECT_EQ(m.counts().bivariate, 4u);
  EXPECT_EQ(m.counts().general, 0u);
  // Each cell is its node's clipped quadric.
  for (const core::LeafCell& cell : m.cells(0.1))
    EXPECT_TRUE(cell.surface.same_bits(m.nodes[cell.node].surface)) << "node " << cell.node;
}

// The message of what `f` throws ("(no exception)" if nothing).
template <class F>
std::string thrown_message(F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no exception)";
}

TEST(Cut, InvalidLevelsAreRefused) {
  const core::Model m = hand_built();
  for (double level : {-0.1, -1e-300, kNaN}) {
    EXPECT_THROW(m.cells(level), std::runtime_error) << level;
    EXPECT_THROW(m.counts(level), std::runtime_error) << level;
    const std::string e = thrown_message([&] { m.cells(level); });
    EXPECT_EQ(e.rfind("error level must be a finite number >= 0", 0), 0u) << e;
  }
  EXPECT_NO_THROW(m.cells(0.0));
  EXPECT_NO_THROW(m.cells(std::nullopt));
}

TEST(Cut, InnerNodeWithoutFitIsReplacedByItsChildren) {
  core::Model m = hand_built();
  m.nodes[1].surface.kind = core::CellKind::Empty;  // e.g. a failed fit
  EXPECT_EQ(cut_nodes(m, 0.3), (std::vector<std::uint32_t>{3, 4, 2}));
  m.nodes[1].first_child = 0xFFFF;  // a hand-built malformed tree is refused, not followed
  m.nodes[1].surface.kind = core::CellKind::General;
  EXPECT_THROW(m.cells(0.0), std::runtime_error);
  EXPECT_THROW(m.cells(), std::runtime_error);
  EXPECT_THROW(m.counts(0.0), std::runtime_error);
}

// ---- Round trip and layout.

bool same_bits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

// Box, frame, coefficients and kind bit for bit: the part TreeNode and LeafCell share.
void expect_same_clipped_quadric(const core::ClippedQuadric& x, const core::ClippedQuadric& y) {
  for (int k = 0; k < 3; ++k) {
    EXPECT_TRUE(same_bits(x.box.lo[k], y.box.lo[k]));
    EXPECT_TRUE(same_bits(x.box.hi[k], y.box.hi[k]));
    EXPECT_TRUE(same_bits(x.frame.center[k], y.frame.center[k]));
  }
  EXPECT_TRUE(same_bits(x.frame.inv_scale, y.frame.inv_scale));
  for (int k = 0; k < 10; ++k) EXPECT_TRUE(same_bits(x.quadric.c[k], y.quadric.c[k]));
  EXPECT_EQ(x.kind, y.kind);
}

void expect_identical(const core::Model& a, const core::Model& b) {
  EXPECT_TRUE(same_bits(a.transform.scale(), b.transform.scale()));
  EXPECT_TRUE(same_bits(a.transform.inv_scale(), b.transform.inv_scale()));
  for (int i = 0; i < 3; ++i)
    EXPECT_TRUE(same_bits(a.transform.offset()[i], b.transform.offset()[i]));
  EXPECT_TRUE(same_bits(a.diagonal, b.diagonal));
  EXPECT_EQ(a.point_count, b.point_count);
  EXPECT_TRUE(same_bits(a.options.error, b.options.error));
  EXPECT_EQ(a.options.max_depth, b.options.max_depth);
  EXPECT_EQ(a.options.min_points, b.options.min_points);
  // An unset alpha is stored as MPU's.
  ASSERT_TRUE(b.options.alpha.has_value());
  EXPECT_TRUE(same_bits(a.options.alpha.value_or(core::kMpuAlpha), *b.options.alpha));
  // A model not made by reconstruct may leave the kernel unset: it is stored as the B-spline.
  EXPECT_EQ(a.options.kernel.value_or(core::WeightKernel::BSpline), b.options.kernel);
  EXPECT_EQ(a.options.split, b.options.split);
  ASSERT_EQ(a.nodes.size(), b.nodes.size());
  for (std::size_t i = 0; i < a.nodes.size(); ++i) {
    const core::TreeNode &x = a.nodes[i], &y = b.nodes[i];
    expect_same_clipped_quadric(x.surface, y.surface);
    EXPECT_TRUE(same_bits(x.error, y.error));
    EXPECT_EQ(x.point_count, y.point_count);
    EXPECT_EQ(x.first_child, y.first_child);
    EXPECT_EQ(x.split_axis, y.split_axis);
    EXPECT_EQ(x.depth, y.depth);
    EXPECT_EQ(x.reserved, y.reserved);
    EXPECT_TRUE(same_bits(x.split, y.split));
  }
  const std::vector<core::LeafCell> la = a.cells(), lb = b.cells();
  ASSERT_EQ(la.size(), lb.size());
  for (std::size_t i = 0; i < la.size(); ++i) {
    const core::LeafCell &x = la[i], &y = lb[i];
    expect_same_clipped_quadric(x.surface, y.surface);
    EXPECT_EQ(x.node, y.node);
  }
}

TEST(ModelFile, RoundTripIsBitExact) {
  core::Model m = hand_built();
  m.nodes[3].surface.quadric.c[2] = -0.0;  // signed zero and subnormals survive
  m.nodes[3].surface.quadric.c[4] = 4.9e-324;
  const auto bytes = core::serialize_model(m, "mem.qsm");
  EXPECT_EQ(bytes.size(), 120u + 9 * 192 + 4 * 168 + 4);
  expect_identical(m, core::parse_model(bytes, "mem.qsm"));

  const auto path = std::filesystem::temp_directory_path() / "quadrics_test_roundtrip.qsm";
  core::save_model(path, m);
  EXPECT_EQ(std::filesystem::file_size(path), bytes.size());
  for (const auto& e : std::filesystem::directory_iterator(path.parent_path()))
    EXPECT_EQ(e.path().filename().string().find(".quadrics_test_roundtrip.qsm.tmp"),
              std::string::npos);
  expect_identical(m, core::load_model(path));
  std::filesystem::remove(path);
}

std::uint32_t le32(const std::vector<std::byte>& b, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= std::uint32_t(b[at + i]) << (8 * i);
  return v;
}
double le_f64(const std::vector<std::byte>& b, std::size_t at) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= std::uint64_t(b[at + i]) << (8 * i);
  return std::bit_cast<double>(v);
}

// An independent bitwise CRC-32 (the table-driven one in the loader must agree).
std::uint32_t crc32_bitwise(const std::vector<std::byte>& b, std::size_t n) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < n; ++i) {
    c ^= std::uint32_t(b[i]);
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1)));
  }
  return ~c;
}

TEST(ModelFile, LayoutMatchesTheSpec) {
  const core::Model m = hand_built();
  const auto b = core::serialize_model(m, "mem.qsm");
  EXPECT_EQ(std::memcmp(b.data(), "QSM\0", 4), 0);
  EXPECT_EQ(le32(b, 4), 2u);    // version
  EXPECT_EQ(le32(b, 8), 120u);  // header size
  EXPECT_EQ(le32(b, 12), 192u);
  EXPECT_EQ(le32(b, 16), 168u);
  EXPECT_EQ(le32(b, 20), 9u);  // node count (u64)
  EXPECT_EQ(le32(b, 28), 4u);  // leaf count (u64)
  EXPECT_EQ(le_f64(b, 36), 2.5);
  EXPECT_EQ(le_f64(b, 44), -1.0);
  EXPECT_EQ(le_f64(b, 68), 1.0);    // diagonal
  EXPECT_EQ(le32(b, 76), 1234u);    // point count
  EXPECT_EQ(le_f64(b, 84), 0.01);   // error
  EXPECT_EQ(le32(b, 92), 3u);       // max depth
  EXPECT_EQ(le32(b, 96), 15u);      // min points
  EXPECT_EQ(le_f64(b, 100), 0.75);  // alpha
  EXPECT_EQ(le32(b, 108), 1u);      // gaussian
  EXPECT_EQ(le32(b, 112), 1u);      // point median
  const std::size_t node1 = 120 + 192;
  EXPECT_EQ(le_f64(b, node1 + 24), 0.5);  // node 1 box hi x (split at 0.5)
  EXPECT_EQ(le_f64(b, node1 + 80), m.nodes[1].surface.quadric.c[0]);
  EXPECT_EQ(le32(b, node1 + 160), 2u);     // kind general
  EXPECT_EQ(le_f64(b, node1 + 168), 0.2);  // error
  EXPECT_EQ(le32(b, node1 + 176), m.nodes[1].first_child);
  EXPECT_EQ(std::uint8_t(b[node1 + 180]), 1u);  // split axis
  EXPECT_EQ(std::uint8_t(b[node1 + 181]), 1u);  // depth
  EXPECT_EQ(le_f64(b, node1 + 184), 0.5);       // split
  const std::size_t leaf2 = 120 + 9 * 192 + 2 * 168;
  EXPECT_EQ(le32(b, leaf2 + 160), 1u);  // bivariate
  EXPECT_EQ(le32(b, leaf2 + 164), 8u);  // node 8
  EXPECT_EQ(le32(b, b.size() - 4), crc32_bitwise(b, b.size() - 4));
}

std::uint64_t le64(const std::vector<std::byte>& b, std::size_t at) {
  return std::uint64_t(le32(b, at)) | std::uint64_t(le32(b, at + 4)) << 32;
}

// The leaf records of a file image, decoded straight from the bytes (layout in model.hpp).
std::vector<core::LeafCell> leaf_records(const std::vector<std::byte>& b) {
  const std::uint64_t nodes = le64(b, 20), leaves = le64(b, 28);
  std::vector<core::LeafCell> out(leaves);
  for (std::size_t i = 0; i < leaves; ++i) {
    const std::size_t at = 120 + nodes * 192 + i * 168;
    core::ClippedQuadric& s = out[i].surface;
    for (int k = 0; k < 3; ++k) {
      s.box.lo[k] = le_f64(b, at + 8 * k);
      s.box.hi[k] = le_f64(b, at + 24 + 8 * k);
      s.frame.center[k] = le_f64(b, at + 48 + 8 * k);
    }
    s.frame.inv_scale = le_f64(b, at + 72);
    for (int k = 0; k < 10; ++k) s.quadric.c[k] = le_f64(b, at + 80 + 8 * k);
    s.kind = core::CellKind(le32(b, at + 160));
    out[i].node = le32(b, at + 164);
  }
  return out;
}

// The file's leaf records are the cut at the model's error (here: the finest cut), each
// repeating its node's clipped quadric bit for bit.
TEST(Cut, AtTheModelErrorGivesTheStoredLeaves) {
  const core::Model m = hand_built();
  const auto cells = m.cells(m.options.error);
  const auto finest = m.cells();
  const auto stored = leaf_records(core::serialize_model(m, "mem.qsm"));
  ASSERT_EQ(cells.size(), 4u);
  ASSERT_EQ(cells.size(), stored.size());
  ASSERT_EQ(cells.size(), finest.size());
  for (std::size_t i = 0; i < cells.size(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(cells[i].node, stored[i].node);
    EXPECT_EQ(cells[i].node, finest[i].node);
    expect_same_clipped_quadric(cells[i].surface, stored[i].surface);
    expect_same_clipped_quadric(cells[i].surface, finest[i].surface);
    expect_same_clipped_quadric(cells[i].surface, m.nodes[cells[i].node].surface);
  }
}

// ---- Corruption: each class is refused with its message.

std::string error_of(const std::vector<std::byte>& bytes) {
  try {
    core::parse_model(bytes, "model.qsm");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "(accepted)";
}

void fix_crc(std::vector<std::byte>& b) {
  const std::uint32_t c = crc32_bitwise(b, b.size() - 4);
  for (int i = 0; i < 4; ++i) b[b.size() - 4 + i] = std::byte((c >> (8 * i)) & 0xFF);
}
void put32(std::vector<std::byte>& b, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b[at + i] = std::byte((v >> (8 * i)) & 0xFF);
}
void put64(std::vector<std::byte>& b, std::size_t at, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) b[at + i] = std::byte((v >> (8 * i)) & 0xFF);
}
void put_f64(std::vector<std::byte>& b, std::size_t at, double v) {
  put64(b, at, std::bit_cast<std::uint64_t>(v));
}

TEST(ModelFile, EveryTruncationIsRefused) {
  const auto good = core::serialize_model(hand_built(), "mem.qsm");
  for (std::size_t n = 0; n < good.size(); ++n) {
    const std::vector<std::byte> cut(good.begin(), good.begin() + std::ptrdiff_t(n));
    const std::string e = error_of(cut);
    if (n < 4) {
      EXPECT_NE(e.find("model.qsm: "), std::string::npos) << n;
      EXPECT_NE(e, "(accepted)");
    } else {
      EXPECT_EQ(e.rfind("model.qsm: truncated: ", 0), 0u) << n << ": " << e;
    }
  }
}

struct Corruption {
  const char* what;
  std::function<void(std::vector<std::byte>&)> patch;
  const char* message;  // substring of the error
  bool fix_checksum = true;
};

TEST(ModelFile, EveryCorruptionClassIsRefused) {
  const core::Model m = hand_built();
  const auto good = core::serialize_model(m, "mem.qsm");
  const std::size_t N = 120, L = 120 + 9 * 192;
  auto node = [&](std::size_t i, std::size_t field) { return N + i * 192 + field; };
  auto leaf = [&](std::size_t i, std::size_t field) { return L + i * 168 + field; };
  const Corruption cases[] = {
      {"magic", [](auto& b) { b[0] = std::byte('X'); }, "not a .qsm model", false},
      {"version", [](auto& b) { put32(b, 4, 3); }, "unsupported version: 3", false},
      {"header size", [](auto& b) { put32(b, 8, 128); }, "corrupt: header/record sizes", false},
      {"node record size", [](auto& b) { put32(b, 12, 200); }, "header/record sizes", false},
      {"huge node count", [](auto& b) { put64(b, 20, 1ull << 60); }, "truncated: header", false},
      {"huge leaf count", [](auto& b) { put64(b, 28, ~0ull); }, "truncated: header", false},
      {"fewer leaves", [](auto& b) { put64(b, 28, 3); }, "trailing bytes", false},
      {"no nodes",
       [&](auto& b) {
         put64(b, 20, 0);
         put64(b, 28, 0);
         b.resize(N + 4);
       },
       "no root node"},
      {"flipped bit", [&](auto& b) { b[node(2, 80)] ^= std::byte(1); }, "checksum mismatch", false},
      {"scale", [](auto& b) { put_f64(b, 36, 0); }, "transform scale is not finite and positive"},
      {"scale inf", [](auto& b) { put_f64(b, 36, INFINITY); },
       "transform scale is not finite and positive"},
      {"offset", [](auto& b) { put_f64(b, 52, kNaN); }, "transform offset is not finite"},
      {"diagonal", [](auto& b) { put_f64(b, 68, -1); }, "diagonal is not positive"},
      {"option error", [](auto& b) { put_f64(b, 84, kNaN); }, "option error is not finite"},
      {"alpha", [](auto& b) { put_f64(b, 100, 0); }, "alpha is not positive"},
      {"kernel", [](auto& b) { put32(b, 108, 9); }, "unknown weight kernel 9"},
      {"split rule", [](auto& b) { put32(b, 112, 5); }, "unknown split rule 5"},
      // Version 1's reserved field is version 2's sheet record count.
      {"reserved",
       [](auto& b) {
         put32(b, 4, 1);
         put32(b, 116, 1);
       },
       "reserved header field"},
      {"sheet records past the end", [](auto& b) { put32(b, 116, 1); },
       "truncated: header announces 9 nodes, 4 leaves and 1 sheet records"},
      {"NaN coefficient", [&](auto& b) { put_f64(b, node(4, 80 + 8 * 9), kNaN); },
       "node 4 quadric coefficient is not finite"},
      {"inf box", [&](auto& b) { put_f64(b, node(3, 0), -INFINITY); }, "node 3 box is not finite"},
      {"inverted box", [&](auto& b) { put_f64(b, node(3, 8), 2.0); }, "node 3 box has lo > hi"},
      {"box outside root", [&](auto& b) { put_f64(b, node(5, 40), 1.5); },
       "node 5 box is outside the root box"},
      {"box outside parent", [&](auto& b) { put_f64(b, node(3, 24), 0.75); },
       "node 3 box is outside its parent node 1"},
      {"frame scale", [&](auto& b) { put_f64(b, node(1, 72), 0); }, "node 1 frame scale"},
      {"frame center", [&](auto& b) { put_f64(b, node(1, 48), INFINITY); }, "frame center"},
      {"node kind", [&](auto& b) { put32(b, node(2, 160), 7); }, "node 2 has unknown kind 7"},
      {"node error", [&](auto& b) { put_f64(b, node(2, 168), -0.5); }, "node 2 error is negative"},
      {"node error NaN", [&](auto& b) { put_f64(b, node(2, 168), kNaN); }, "node 2 error"},
      {"child out of range", [&](auto& b) { put32(b, node(4, 176), 8); }, "node 4 has child"},
      {"child before parent", [&](auto& b) { put32(b, node(4, 176), 1); }, "node 4 has child"},
      {"child is self", [&](auto& b) { put32(b, node(4, 176), 4); }, "node 4 has child"},
      {"two parents", [&](auto& b) { put32(b, node(4, 176), m.nodes[2].first_child); },
       "has two parents"},
      {"orphan", [&](auto& b) { put32(b, node(4, 176), 0); }, "node 7 is not reachable"},
      {"split axis", [&](auto& b) { b[node(0, 180)] = std::byte(3); }, "node 0 splits axis 3"},
      // Depths follow the tree and the model's --max-depth (depth 200 used to load).
      {"depth 200", [&](auto& b) { b[node(7, 181)] = std::byte(200); },
       "corrupt: node 7 has depth 200, expected 3 (its parent node 4's + 1)"},
      {"root depth", [&](auto& b) { b[node(0, 181)] = std::byte(1); },
       "corrupt: node 0 (the root) has depth 1, expected 0"},
      {"max depth", [](auto& b) { put32(b, 92, 2); },
       "corrupt: node 7 has depth 3, beyond the model's --max-depth 2"},
      {"split NaN", [&](auto& b) { put_f64(b, node(0, 184), kNaN); }, "node 0 split"},
      {"leaf NaN", [&](auto& b) { put_f64(b, leaf(1, 80), kNaN); }, "leaf 1 quadric"},
      // A leaf record must repeat its node bit for bit: any field that differs is refused.
      {"leaf box", [&](auto& b) { put_f64(b, leaf(1, 0), -3); },
       "corrupt: leaf 1 disagrees with its node 7"},
      {"leaf box hi", [&](auto& b) { put_f64(b, leaf(2, 32), 0.9); },
       "corrupt: leaf 2 disagrees with its node 8"},
      {"leaf coefficient", [&](auto& b) { put_f64(b, leaf(0, 80 + 8 * 3), 0.125); },
       "corrupt: leaf 0 disagrees with its node 3"},
      {"leaf coefficient ulp",
       [&](auto& b) {
         put64(b, leaf(0, 80), std::bit_cast<std::uint64_t>(le_f64(b, leaf(0, 80))) ^ 1);
       },
       "corrupt: leaf 0 disagrees with its node 3"},
      {"leaf frame center", [&](auto& b) { put_f64(b, leaf(3, 56), 0.123); },
       "corrupt: leaf 3 disagrees with its node 5"},
      {"leaf inv scale", [&](auto& b) { put_f64(b, leaf(1, 72), 3.0); },
       "corrupt: leaf 1 disagrees with its node 7"},
      {"leaf other kind", [&](auto& b) { put32(b, leaf(0, 160), 2); },
       "corrupt: leaf 0 disagrees with its node 3"},
      // Leaf records follow Model::cells() order and count.
      {"leaf order",
       [&](auto& b) {
         put32(b, leaf(1, 164), 8);
         put32(b, leaf(2, 164), 7);
       },
       "corrupt: leaf 1 refers to node 8, expected node 7"},
      {"leaf on empty node", [&](auto& b) { put32(b, leaf(3, 164), 6); },
       "corrupt: leaf 3 refers to node 6, expected node 5"},
      {"missing leaf record",
       [&](auto& b) {
         put64(b, 28, 3);
         b.erase(b.begin() + std::ptrdiff_t(leaf(3, 0)), b.begin() + std::ptrdiff_t(leaf(4, 0)));
       },
       "corrupt: 3 leaf records for 4 non-empty leaf nodes"},
      {"extra leaf record",
       [&](auto& b) {
         put64(b, 28, 5);
         const std::vector<std::byte> copy(b.begin() + std::ptrdiff_t(leaf(3, 0)),
                                           b.begin() + std::ptrdiff_t(leaf(4, 0)));
         b.insert(b.begin() + std::ptrdiff_t(leaf(4, 0)), copy.begin(), copy.end());
       },
       "corrupt: 5 leaf records for 4 non-empty leaf nodes"},
      {"leaf kind", [&](auto& b) { put32(b, leaf(0, 160), 3); }, "leaf 0 has unknown kind 3"},
      {"leaf empty", [&](auto& b) { put32(b, leaf(0, 160), 0); }, "leaf 0 is empty"},
      {"leaf node range", [&](auto& b) { put32(b, leaf(3, 164), 9); }, "leaf 3 refers to node 9"},
      {"leaf inner node", [&](auto& b) { put32(b, leaf(3, 164), 4); },
       "leaf 3 refers to inner node 4"},
      {"leaf scale", [&](auto& b) { put_f64(b, leaf(2, 72), -1); }, "leaf 2 frame scale"},
  };
  for (const Corruption& c : cases) {
    auto bytes = good;
    c.patch(bytes);
    if (c.fix_checksum) fix_crc(bytes);
    const std::string e = error_of(bytes);
    EXPECT_EQ(e.rfind("model.qsm: ", 0), 0u) << c.what << ": " << e;
    EXPECT_NE(e.find(c.message), std::string::npos) << c.what << ": " << e;
  }
  // Unpatched (with a recomputed checksum) it loads: the patches are what is refused.
  auto same = good;
  fix_crc(same);
  EXPECT_EQ(error_of(same), "(accepted)");
}

TEST(ModelFile, SaveRefusesModelsThatWouldNotLoad) {
  core::Model m = hand_built();
  m.nodes[7].surface.quadric.c[3] = kNaN;  // leaf 1 of the file (leaves are the nodes' cells)
  const auto path = std::filesystem::temp_directory_path() / "quadrics_test_refused.qsm";
  try {
    core::save_model(path, m);
    FAIL() << "saved a NaN coefficient";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot save: node 7 quadric coefficient"),
              std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(path));
}

void write_file(const std::filesystem::path& p, const std::vector<std::byte>& b);

// Leaf records only repeat their nodes: a file whose leaf record was edited (and re-checksummed)
// is refused rather than silently rendering a surface the tree does not hold.
TEST(ModelFile, LeafDisagreeingWithItsNodeIsRefused) {
  auto bytes = core::serialize_model(hand_built(), "mem.qsm");
  const std::size_t leaf0 = 120 + 9 * 192;
  put_f64(bytes, leaf0 + 80 + 8 * 9, le_f64(bytes, leaf0 + 80 + 8 * 9) + 0.5);  // coefficient j
  fix_crc(bytes);
  const auto path = std::filesystem::temp_directory_path() / "quadrics_test_disagree.qsm";
  write_file(path, bytes);
  try {
    core::load_model(path);
    FAIL() << "loaded a leaf record that disagrees with its node";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind(path.string() + ": corrupt: leaf 0 disagrees with its node 3", 0), 0u)
        << what;
  }
  std::filesystem::remove(path);
}

TEST(ModelTransform, MapsBothWaysAndRefusesBadScales) {
  const core::ModelTransform identity;
  EXPECT_EQ(identity.scale(), 1.0);
  EXPECT_EQ(identity.offset(), Vec3::Zero());
  const core::ModelTransform t(2.5, {-1, 0.5, 3});
  EXPECT_EQ(t.inv_scale(), 1 / 2.5);
  const Vec3 p{0.25, 0.5, 1};
  EXPECT_EQ(t.to_input(p), Vec3(-0.375, 1.75, 5.5));
  EXPECT_EQ(t.to_input(0.5, 1), 1.75);
  EXPECT_NEAR((t.to_normalized(t.to_input(p)) - p).norm(), 0, 1e-15);
  EXPECT_NEAR(t.to_normalized(1.75, 1), 0.5, 1e-15);
  EXPECT_EQ(t.direction_to_normalized(Vec3(2.5, 0, -5)), Vec3(1, 0, -2));
  const Box3 b = t.to_input(Box3({0, 0, 0}, {1, 1, 1}));
  EXPECT_EQ(b.lo, Vec3(-1, 0.5, 3));
  EXPECT_EQ(b.hi, Vec3(1.5, 3, 5.5));
  for (double bad : {0.0, -1.0, kNaN, double(INFINITY)})
    EXPECT_THROW(core::ModelTransform(bad, Vec3::Zero()), std::runtime_error) << bad;
  EXPECT_THROW(core::ModelTransform(1, Vec3(0, kNaN, 0)), std::runtime_error);
  EXPECT_THROW(core::ModelTransform(1, Vec3(INFINITY, 0, 0)), std::runtime_error);
}

TEST(ModelFile, MissingFileIsAClearError) {
  try {
    core::load_model("/nonexistent/dir/x.qsm");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("/nonexistent/dir/x.qsm: cannot open", 0), 0u);
  }
}

// The fuzz corpus's valid seeds must load with this build (regenerate them with
// `test_core --gtest_also_run_disabled_tests --gtest_filter=*WriteFuzzCorpus*` when the
// format version changes).
// Version 2: sharp-feature nodes carry their further sheets in sheet records after the leaves.
TEST(ModelFile, SheetsRoundTripBitExactAfterTheLeaves) {
  const core::Model m = test::cube_model(3);
  std::size_t featured = 0;
  for (const core::TreeNode& n : m.nodes) featured += n.surface.has_sheets();
  ASSERT_GT(featured, 8u);
  const auto b = core::serialize_model(m, "mem.qsm");
  EXPECT_EQ(le32(b, 4), 2u);
  EXPECT_EQ(le32(b, 116), featured);
  const std::size_t leaves = m.cells().size();
  EXPECT_EQ(b.size(), 120 + m.nodes.size() * 192 + leaves * 168 + featured * 248 + 4);
  const std::size_t record = 120 + m.nodes.size() * 192 + leaves * 168;
  EXPECT_EQ(le32(b, record), 0u);                  // the root's record first
  EXPECT_EQ(std::uint8_t(b[record + 4]), 3u);      // three sheets
  EXPECT_EQ(le_f64(b, record + 8 + 2 * 80), 0.0);  // sheet 3 unused: zeros
  expect_identical(m, core::parse_model(b, "mem.qsm"));
  const core::Model back = core::parse_model(b, "mem.qsm");
  for (std::size_t i = 0; i < m.nodes.size(); ++i)
    EXPECT_TRUE(back.nodes[i].surface.same_bits(m.nodes[i].surface)) << i;
}

TEST(ModelFile, CorruptSheetRecordsAreRefused) {
  const core::Model m = test::cube_model(2);
  const auto good = core::serialize_model(m, "model.qsm");
  const std::size_t leaves = m.cells().size(), nodes = m.nodes.size();
  const std::size_t count = le32(good, 116);
  ASSERT_GE(count, 2u);
  auto rec = [&](std::size_t i) { return 120 + nodes * 192 + leaves * 168 + i * 248; };
  auto node_kind = [&](std::size_t i) { return 120 + i * 192 + 160; };
  struct Case {
    const char* what;
    std::function<void(std::vector<std::byte>&)> patch;
    const char* message;
  };
  const std::vector<Case> cases = {
      {"out of order", [&](auto& b) { put32(b, rec(1), le32(b, rec(0))); },
       "sheet record 1 names node 0 (records name distinct nodes in increasing order"},
      {"node range", [&](auto& b) { put32(b, rec(count - 1), 999); }, "names node 999"},
      {"on a bivariate node", [&](auto& b) { put32(b, node_kind(0), 1); },
       "sheet record 0 names node 0 of kind bivariate"},
      {"five sheets", [&](auto& b) { b[rec(0) + 4] = std::byte(5); }, "has 5 sheets (2 to 4)"},
      {"unknown op", [&](auto& b) { b[rec(0) + 5] = std::byte(7); }, "unknown sheet operation"},
      {"reserved", [&](auto& b) { b[rec(0) + 7] = std::byte(1); }, "non-zero reserved byte"},
      {"past the sheets", [&](auto& b) { put_f64(b, rec(0) + 8 + 2 * 80, 1.0); },
       "non-zero coefficient past its sheets"},
      {"NaN", [&](auto& b) { put_f64(b, rec(0) + 8, std::nan("")); },
       "node 0 sheet coefficient is not finite"},
      {"edge of three", [&](auto& b) { put32(b, node_kind(0), 4); },
       "node 0 is edge with 3 sheets"},
      {"missing record",
       [&](auto& b) {
         put32(b, 116, std::uint32_t(count - 1));
         b.erase(b.begin() + std::ptrdiff_t(rec(count - 1)),
                 b.begin() + std::ptrdiff_t(rec(count)));
       },
       "is corner but has no sheet record"},
  };
  for (const Case& c : cases) {
    auto bytes = good;
    c.patch(bytes);
    fix_crc(bytes);
    const std::string e = error_of(bytes);
    EXPECT_NE(e.find(c.message), std::string::npos) << c.what << ": " << e;
  }
  auto same = good;
  fix_crc(same);
  EXPECT_EQ(error_of(same), "(accepted)");
}

TEST(ModelFile, FuzzCorpusSeedsLoad) {
  const std::filesystem::path dir =
      std::filesystem::path(QUADRICS_SOURCE_DIR) / "tests/fuzz/corpus/model";
  ASSERT_TRUE(std::filesystem::exists(dir / "tree.qsm"));
  // Written by an earlier build as version 1 (no sheet records): still read.
  std::ifstream in(dir / "tree.qsm", std::ios::binary);
  char header[8] = {};
  in.read(header, 8);
  EXPECT_EQ(header[4], 1);
  EXPECT_GT(core::load_model(dir / "cube_corners.qsm").nodes[0].surface.sheet_count, 1);
  EXPECT_EQ(core::load_model(dir / "tree.qsm").nodes.size(), 9u);
  EXPECT_EQ(core::load_model(dir / "root.qsm").cells().size(), 1u);
  EXPECT_THROW(core::load_model(dir / "tree_truncated.qsm"), std::runtime_error);
}

void write_file(const std::filesystem::path& p, const std::vector<std::byte>& b) {
  std::ofstream out(p, std::ios::binary);
  out.write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
}

TEST(ModelFile, DISABLED_WriteFuzzCorpus) {
  const std::filesystem::path dir =
      std::filesystem::path(QUADRICS_SOURCE_DIR) / "tests/fuzz/corpus/model";
  std::filesystem::create_directories(dir);
  const auto tree = core::serialize_model(hand_built(), "tree.qsm");
  write_file(dir / "tree.qsm", tree);
  write_file(dir / "tree_truncated.qsm", {tree.begin(), tree.begin() + 700});
  core::Model root;
  root.nodes.push_back(make_node(Box3{{0, 0, 0}, {1, 1, 1}}, core::CellKind::General, 0.001, 0));
  const auto one = serialize_model(root, "root.qsm");
  write_file(dir / "root.qsm", one);
  write_file(dir / "root_header_only.qsm", {one.begin(), one.begin() + 120});
  write_file(dir / "cube_corners.qsm", core::serialize_model(test::cube_model(2), "cube.qsm"));
}

}  // namespace
}  // namespace quadrics
