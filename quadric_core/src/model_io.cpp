// The .qsm model file: explicit little-endian, field-by-field serialization (no struct dumps),
// validated completely on load. The layout is specified in model.hpp (namespace qsm_format).
#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "quadric_core/model.hpp"
#include "util/atomic_file.hpp"
#include "util/error.hpp"

namespace quadrics::core {
namespace {

// ---- CRC-32 (IEEE 802.3, the zlib / PNG polynomial), table built at compile time.
constexpr std::array<std::uint32_t, 256> make_crc_table() {
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    table[i] = c;
  }
  return table;
}
constexpr std::array<std::uint32_t, 256> kCrcTable = make_crc_table();

std::uint32_t crc32(std::span<const std::byte> bytes) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::byte b : bytes) c = kCrcTable[(c ^ std::uint32_t(b)) & 0xFF] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

// ---- Writing.
class Writer {
 public:
  void u8(std::uint8_t v) { bytes_.push_back(std::byte(v)); }
  void u16(std::uint16_t v) { put(v, 2); }
  void u32(std::uint32_t v) { put(v, 4); }
  void u64(std::uint64_t v) { put(v, 8); }
  void f64(double v) { u64(std::bit_cast<std::uint64_t>(v)); }
  void raw(const char* s, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) bytes_.push_back(std::byte(s[i]));
  }
  void reserve(std::size_t n) { bytes_.reserve(n); }
  std::size_t size() const { return bytes_.size(); }
  std::vector<std::byte>& bytes() { return bytes_; }

 private:
  void put(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) bytes_.push_back(std::byte((v >> (8 * i)) & 0xFF));
  }
  std::vector<std::byte> bytes_;
};

void write_box(Writer& w, const Box3& b) {
  for (double v : b.lo) w.f64(v);
  for (double v : b.hi) w.f64(v);
}
// box, frame and coefficients: the part of node and leaf records that a ClippedQuadric holds
// (the kind follows later in both records).
void write_surface(Writer& w, const ClippedQuadric& s) {
  write_box(w, s.box);
  for (double v : s.frame.center) w.f64(v);
  w.f64(s.frame.inv_scale);
  for (double v : s.quadric.c) w.f64(v);
}

// ---- Reading: a bounds-checked cursor. Sizes are checked against the file before any
// allocation, so the cursor itself only guards against logic errors.
class Reader {
 public:
  Reader(std::span<const std::byte> bytes, const std::string& name) : bytes_(bytes), name_(name) {}

  std::uint8_t u8() { return std::uint8_t(get(1)); }
  std::uint16_t u16() { return std::uint16_t(get(2)); }
  std::uint32_t u32() { return std::uint32_t(get(4)); }
  std::uint64_t u64() { return get(8); }
  double f64() { return std::bit_cast<double>(get(8)); }
  void skip(std::size_t n) {
    need(n);
    pos_ += n;
  }
  std::size_t pos() const { return pos_; }

 private:
  void need(std::size_t n) const {
    if (bytes_.size() - pos_ < n)
      quadrics::fail(name_, "truncated: needs " + std::to_string(pos_ + n) + " bytes, file has " +
                                std::to_string(bytes_.size()));
  }
  std::uint64_t get(int n) {
    need(std::size_t(n));
    std::uint64_t v = 0;
    for (int i = 0; i < n; ++i) v |= std::uint64_t(bytes_[pos_ + i]) << (8 * i);
    pos_ += std::size_t(n);
    return v;
  }
  std::span<const std::byte> bytes_;
  const std::string& name_;
  std::size_t pos_ = 0;
};

Box3 read_box(Reader& r) {
  Box3 b;
  for (double& v : b.lo) v = r.f64();
  for (double& v : b.hi) v = r.f64();
  return b;
}
void read_surface(Reader& r, ClippedQuadric& s) {
  s.box = read_box(r);
  for (double& v : s.frame.center) v = r.f64();
  s.frame.inv_scale = r.f64();
  for (double& v : s.quadric.c) v = r.f64();
}

// ---- Validation, shared by save (refuse to write a bad model) and load.
class Validator {
 public:
  // `where`: "<file>: corrupt" or "<file>: cannot save".
  explicit Validator(std::string where) : where_(std::move(where)) {}

  [[noreturn]] void fail(const std::string& what) const { quadrics::fail(where_, what); }
  void finite(double v, const std::string& what) const {
    if (!std::isfinite(v)) fail(what + " is not finite");
  }
  void box(const Box3& b, const std::string& what) const {
    for (int i = 0; i < 3; ++i) {
      finite(b.lo[i], what + " box");
      finite(b.hi[i], what + " box");
      if (!(b.lo[i] <= b.hi[i])) fail(what + " box has lo > hi on axis " + std::to_string(i));
    }
  }
  void surface(const ClippedQuadric& s, const std::string& what) const {
    box(s.box, what);
    for (double v : s.frame.center) finite(v, what + " frame center");
    finite(s.frame.inv_scale, what + " frame scale");
    if (!(s.frame.inv_scale > 0)) fail(what + " frame scale is not positive");
    for (double v : s.quadric.c) finite(v, what + " quadric coefficient");
    const bool stored_kind = s.kind == CellKind::Empty || s.kind == CellKind::Bivariate ||
                             s.kind == CellKind::General || s.kind == CellKind::Edge ||
                             s.kind == CellKind::Corner;
    if (!stored_kind) fail(what + " has unknown kind " + std::to_string(std::uint32_t(s.kind)));
    sheets(s, what);
  }
  // A feature cell's sheets agree with its kind (edge: 2, corner: 3 or 4) and are finite.
  void sheets(const ClippedQuadric& s, const std::string& what) const {
    const bool edge = s.kind == CellKind::Edge, corner = s.kind == CellKind::Corner;
    const int n = s.sheet_count;
    if ((edge && n != 2) || (corner && (n < 3 || n > kMaxSheets)) || (!edge && !corner && n != 1))
      fail(what + " is " + to_string(s.kind) + " with " + std::to_string(n) + " sheets");
    if (std::uint8_t(s.outer) > 1 || std::uint8_t(s.inner) > 1)
      fail(what + " has an unknown sheet operation");
    for (int k = 1; k < n; ++k)
      for (double v : s.sheet(k).c) finite(v, what + " sheet coefficient");
  }

 private:
  std::string where_;
};

std::string node_name(std::size_t i) { return "node " + std::to_string(i); }
std::string leaf_name(std::size_t i) { return "leaf " + std::to_string(i); }

void validate_header(const Model& m, const Validator& v) {
  v.finite(m.diagonal, "diagonal");
  if (!(m.diagonal > 0)) v.fail("diagonal is not positive");
  const ReconstructOptions& o = m.options;
  v.finite(o.error, "option error");
  if (!(o.error >= 0)) v.fail("option error is negative");
  if (o.alpha) {
    v.finite(*o.alpha, "option alpha");
    if (!(*o.alpha > 0)) v.fail("option alpha is not positive");
  }
  if (o.kernel && !is_known(*o.kernel))
    v.fail("unknown weight kernel " + std::to_string(std::uint32_t(*o.kernel)));
  if (!is_known(o.split)) v.fail("unknown split rule " + std::to_string(std::uint32_t(o.split)));
  if (m.nodes.empty()) v.fail("the tree has no root node");
  if (m.nodes.size() > 0xFFFFFFFFull) v.fail("too many nodes for 32-bit indices");
}

// Tree shape: every child index is after its parent and inside the array, children are the
// adjacent pair (first_child, first_child + 1), and every node but the root has exactly one
// parent. Since parents precede children, the shape is acyclic and every node is reachable.
void validate_nodes(const Model& m, const Validator& v) {
  const std::size_t n = m.nodes.size();
  const Box3& root = m.root_box();
  for (std::size_t i = 0; i < n; ++i) {
    const TreeNode& node = m.nodes[i];
    const std::string name = node_name(i);
    v.surface(node.surface, name);
    if (!root.contains(node.box())) v.fail(name + " box is outside the root box");
    v.finite(node.error, name + " error");
    if (!(node.error >= 0)) v.fail(name + " error is negative");
    v.finite(node.split, name + " split");
  }
  // Depths follow the tree (the root 0, each child its parent's + 1) and stay within the
  // model's --max-depth: the tracers and the mesher size their per-depth state by them.
  if (m.nodes[0].depth != 0)
    v.fail("node 0 (the root) has depth " + std::to_string(m.nodes[0].depth) + ", expected 0");
  std::vector<std::uint8_t> has_parent(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const TreeNode& node = m.nodes[i];
    if (node.is_leaf()) continue;
    const std::string name = node_name(i);
    if (node.split_axis > 2) v.fail(name + " splits axis " + std::to_string(node.split_axis));
    if (node.first_child <= i || std::size_t(node.first_child) + 1 >= n)
      v.fail(name + " has child index " + std::to_string(node.first_child) +
             " (must be after the node, with its sibling, below " + std::to_string(n) + ")");
    for (std::size_t c = node.first_child; c <= std::size_t(node.first_child) + 1; ++c) {
      if (has_parent[c]) v.fail(node_name(c) + " has two parents");
      has_parent[c] = 1;
      if (!node.box().contains(m.nodes[c].box()))
        v.fail(node_name(c) + " box is outside its parent " + name);
      if (m.nodes[c].depth != node.depth + 1)
        v.fail(node_name(c) + " has depth " + std::to_string(m.nodes[c].depth) + ", expected " +
               std::to_string(node.depth + 1) + " (its parent " + name + "'s + 1)");
      if (m.nodes[c].depth > m.options.max_depth)
        v.fail(node_name(c) + " has depth " + std::to_string(m.nodes[c].depth) +
               ", beyond the model's --max-depth " + std::to_string(m.options.max_depth));
    }
  }
  for (std::size_t i = 1; i < n; ++i)
    if (!has_parent[i]) v.fail(node_name(i) + " is not reachable from the root");
}

// Leaf records repeat their nodes: they must be exactly Model::cells(), the non-empty leaves in
// depth-first order, each bitwise equal to its node's clipped quadric (a feature node's further
// sheets are stored once, in its sheet record, and the leaf takes them from the node).
void validate_leaves(const Model& m, std::vector<LeafCell>& leaves, const Validator& v) {
  const std::vector<LeafCell> expected = m.cells();
  if (leaves.size() != expected.size())
    v.fail(std::to_string(leaves.size()) + " leaf records for " + std::to_string(expected.size()) +
           " non-empty leaf nodes");
  for (std::size_t i = 0; i < leaves.size(); ++i) {
    LeafCell& leaf = leaves[i];
    const std::string name = leaf_name(i);
    if (leaf.node < m.nodes.size()) {
      const ClippedQuadric& node = m.nodes[leaf.node].surface;
      leaf.surface.sheet_count = node.sheet_count;
      leaf.surface.outer = node.outer, leaf.surface.inner = node.inner;
      leaf.surface.more = node.more;
    }
    v.surface(leaf.surface, name);
    if (leaf.surface.kind == CellKind::Empty)
      v.fail(name + " is empty (only non-empty leaves are stored)");
    if (leaf.node >= m.nodes.size())
      v.fail(name + " refers to node " + std::to_string(leaf.node) + " of " +
             std::to_string(m.nodes.size()));
    if (!m.nodes[leaf.node].is_leaf())
      v.fail(name + " refers to inner node " + std::to_string(leaf.node));
    if (leaf.node != expected[i].node)
      v.fail(name + " refers to node " + std::to_string(leaf.node) + ", expected node " +
             std::to_string(expected[i].node) + " (leaves follow the tree's depth-first order)");
    if (!leaf.surface.same_bits(m.nodes[leaf.node].surface))
      v.fail(name + " disagrees with its node " + std::to_string(leaf.node));
  }
}

void validate_model(const Model& m, const Validator& v) {
  validate_header(m, v);
  validate_nodes(m, v);
}

std::vector<std::byte> serialize(const Model& m) {
  using namespace qsm_format;
  const std::vector<LeafCell> leaves = m.cells();
  std::size_t featured = 0;
  for (const TreeNode& n : m.nodes) featured += n.surface.has_sheets();
  Writer w;
  w.reserve(kHeaderSize + m.nodes.size() * kNodeRecordSize + leaves.size() * kLeafRecordSize +
            featured * kSheetRecordSize + kTrailerSize);
  w.raw(kMagic, 4);
  w.u32(kVersion);
  w.u32(kHeaderSize);
  w.u32(kNodeRecordSize);
  w.u32(kLeafRecordSize);
  w.u64(m.nodes.size());
  w.u64(leaves.size());
  w.f64(m.transform.scale());
  for (double v : m.transform.offset()) w.f64(v);
  w.f64(m.diagonal);
  w.u64(m.point_count);
  w.f64(m.options.error);
  w.u32(m.options.max_depth);
  w.u32(m.options.min_points);
  w.f64(m.options.alpha.value_or(kMpuAlpha));
  w.u32(std::uint32_t(m.options.kernel.value_or(WeightKernel::BSpline)));
  w.u32(std::uint32_t(m.options.split));
  w.u32(std::uint32_t(featured));  // also keeps the records 8-byte aligned
  for (const TreeNode& n : m.nodes) {
    write_surface(w, n.surface);
    w.u32(std::uint32_t(n.surface.kind));
    w.u32(n.point_count);
    w.f64(n.error);
    w.u32(n.first_child);
    w.u8(n.split_axis);
    w.u8(n.depth);
    w.u16(n.reserved);
    w.f64(n.split);
  }
  for (const LeafCell& l : leaves) {
    write_surface(w, l.surface);
    w.u32(std::uint32_t(l.surface.kind));
    w.u32(l.node);
  }
  for (std::size_t i = 0; i < m.nodes.size(); ++i) {
    const ClippedQuadric& s = m.nodes[i].surface;
    if (!s.has_sheets()) continue;
    w.u32(std::uint32_t(i));
    w.u8(s.sheet_count), w.u8(std::uint8_t(s.outer)), w.u8(std::uint8_t(s.inner)), w.u8(0);
    for (int k = 1; k < kMaxSheets; ++k)
      for (double v : s.more[std::size_t(k - 1)].c) w.f64(k < s.sheet_count ? v : 0.0);
  }
  w.u32(crc32(w.bytes()));
  return std::move(w.bytes());
}

// Version 2's sheet records onto their nodes: increasing node indices, each an edge or corner
// node, every such node with one (Validator::sheets then checks the sheets themselves).
void read_sheets(Reader& r, std::uint64_t count, Model& m, const std::string& name) {
  auto fail = [&](const std::string& what) { quadrics::fail(name + ": corrupt", what); };
  std::uint64_t next = 0;  // the lowest node index the next record may name
  for (std::uint64_t i = 0; i < count; ++i) {
    const std::string record = "sheet record " + std::to_string(i);
    const std::uint32_t node = r.u32();
    if (node < next || node >= m.nodes.size())
      fail(record + " names node " + std::to_string(node) +
           " (records name distinct nodes in increasing order, below " +
           std::to_string(m.nodes.size()) + ")");
    next = std::uint64_t(node) + 1;
    ClippedQuadric& s = m.nodes[node].surface;
    if (s.kind != CellKind::Edge && s.kind != CellKind::Corner)
      fail(record + " names node " + std::to_string(node) + " of kind " + to_string(s.kind));
    s.sheet_count = r.u8();
    s.outer = SheetOp(r.u8());
    s.inner = SheetOp(r.u8());
    if (r.u8() != 0) fail(record + " has a non-zero reserved byte");
    if (s.sheet_count < 2 || s.sheet_count > kMaxSheets)
      fail(record + " has " + std::to_string(s.sheet_count) + " sheets (2 to " +
           std::to_string(kMaxSheets) + ")");
    for (int k = 1; k < kMaxSheets; ++k)
      for (double& v : s.more[std::size_t(k - 1)].c) {
        v = r.f64();
        if (k >= s.sheet_count && std::bit_cast<std::uint64_t>(v) != 0)
          fail(record + " has a non-zero coefficient past its sheets");
      }
  }
  for (std::size_t i = 0; i < m.nodes.size(); ++i) {
    const ClippedQuadric& s = m.nodes[i].surface;
    if ((s.kind == CellKind::Edge || s.kind == CellKind::Corner) && !s.has_sheets())
      fail(node_name(i) + " is " + to_string(s.kind) + " but has no sheet record");
  }
}

}  // namespace

std::vector<std::byte> serialize_model(const Model& model, const std::string& name) {
  validate_model(model, Validator(name + ": cannot save"));
  return serialize(model);
}

void save_model(const std::filesystem::path& path, const Model& model) {
  const std::vector<std::byte> bytes = serialize_model(model, path.string());
  util::write_file_atomically(
      path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

Model load_model(const std::filesystem::path& path) {
  const std::string name = path.string();
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) quadrics::fail(name, "cannot open: " + ec.message());
  std::ifstream in(path, std::ios::binary);
  if (!in) quadrics::fail(name, "cannot open for reading");
  std::vector<std::byte> bytes(size);
  in.read(reinterpret_cast<char*>(bytes.data()), std::streamsize(size));
  if (in.gcount() != std::streamsize(size)) quadrics::fail(name, "read failed");
  return parse_model(bytes, name);
}

Model parse_model(std::span<const std::byte> bytes, const std::string& name, bool verify_checksum) {
  using namespace qsm_format;
  Reader r(bytes, name);
  auto fail = [&](const std::string& kind, const std::string& what) {
    quadrics::fail(name + ": " + kind, what);
  };
  if (bytes.size() < 4 || std::memcmp(bytes.data(), kMagic, 4) != 0)
    fail("not a .qsm model", "bad magic (expected \"QSM\\0\")");
  r.skip(4);
  const std::uint32_t version = r.u32();
  if (version != 1 && version != kVersion)
    fail("unsupported version", std::to_string(version) + " (this build reads versions 1 and " +
                                    std::to_string(kVersion) + ")");
  const std::uint32_t header_size = r.u32();
  const std::uint32_t node_size = r.u32();
  const std::uint32_t leaf_size = r.u32();
  if (header_size != kHeaderSize || node_size != kNodeRecordSize || leaf_size != kLeafRecordSize)
    fail("corrupt",
         "header/record sizes " + std::to_string(header_size) + "/" + std::to_string(node_size) +
             "/" + std::to_string(leaf_size) + " (version 1 has " + std::to_string(kHeaderSize) +
             "/" + std::to_string(kNodeRecordSize) + "/" + std::to_string(kLeafRecordSize) + ")");
  const std::uint64_t node_count = r.u64();
  const std::uint64_t leaf_count = r.u64();
  // Check the counts against the file length before allocating anything (no overflow: each
  // count is bounded by the file size first).
  const std::uint64_t available = bytes.size();
  // The header's last field (version 1: reserved, 0) counts version 2's sheet records.
  std::uint64_t sheet_count = 0;
  if (available >= kHeaderSize)
    for (int i = 0; i < 4; ++i) sheet_count |= std::uint64_t(bytes[kHeaderSize - 4 + i]) << (8 * i);
  if (version == 1 && sheet_count != 0) fail("corrupt", "reserved header field is not zero");
  if (node_count > available / kNodeRecordSize || leaf_count > available / kLeafRecordSize ||
      std::uint64_t(kHeaderSize) + node_count * kNodeRecordSize + leaf_count * kLeafRecordSize +
              sheet_count * kSheetRecordSize + kTrailerSize >
          available)
    fail("truncated", "header announces " + std::to_string(node_count) + " nodes, " +
                          std::to_string(leaf_count) + " leaves and " +
                          std::to_string(sheet_count) + " sheet records, file has only " +
                          std::to_string(available) + " bytes");
  const std::uint64_t expected = std::uint64_t(kHeaderSize) + node_count * kNodeRecordSize +
                                 leaf_count * kLeafRecordSize + sheet_count * kSheetRecordSize +
                                 kTrailerSize;
  if (expected != available)
    fail("corrupt", std::to_string(available - expected) + " trailing bytes after the records");
  const std::span<const std::byte> covered = bytes.first(bytes.size() - kTrailerSize);
  std::uint32_t stored_crc = 0;
  for (int i = 0; i < 4; ++i) stored_crc |= std::uint32_t(bytes[covered.size() + i]) << (8 * i);
  if (verify_checksum && crc32(covered) != stored_crc) fail("corrupt", "checksum mismatch");

  Model m;
  const double scale = r.f64();
  Vec3 offset;
  for (double& v : offset) v = r.f64();
  if (!(scale > 0) || !std::isfinite(scale))
    fail("corrupt", "transform scale is not finite and positive");
  if (!offset.allFinite()) fail("corrupt", "transform offset is not finite");
  m.transform = ModelTransform(scale, offset);
  m.diagonal = r.f64();
  m.point_count = r.u64();
  m.options.error = r.f64();
  m.options.max_depth = r.u32();
  m.options.min_points = r.u32();
  m.options.alpha = r.f64();
  m.options.kernel = WeightKernel(r.u32());
  m.options.split = SplitRule(r.u32());
  r.u32();  // the sheet record count, read above
  if (r.pos() != kHeaderSize) fail("corrupt", "internal header size mismatch");
  m.nodes.resize(node_count);
  for (TreeNode& n : m.nodes) {
    read_surface(r, n.surface);
    n.surface.kind = CellKind(r.u32());
    n.point_count = r.u32();
    n.error = r.f64();
    n.first_child = r.u32();
    n.split_axis = r.u8();
    n.depth = r.u8();
    n.reserved = r.u16();
    n.split = r.f64();
  }
  std::vector<LeafCell> leaves(leaf_count);
  for (LeafCell& l : leaves) {
    read_surface(r, l.surface);
    l.surface.kind = CellKind(r.u32());
    l.node = r.u32();
  }
  read_sheets(r, sheet_count, m, name);
  const Validator validator(name + ": corrupt");
  validate_model(m, validator);
  // The records only repeat the tree; once checked against it they are dropped.
  validate_leaves(m, leaves, validator);
  return m;
}

}  // namespace quadrics::core
