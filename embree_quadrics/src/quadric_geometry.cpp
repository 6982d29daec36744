#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include "embree_quadrics/embree_quadrics.hpp"
#include "geometry_data.hpp"

namespace embree_quadrics {
namespace {

std::vector<quadrics::LeafCell> non_empty(std::span<const quadrics::LeafCell> cells) {
  std::vector<quadrics::LeafCell> out;
  out.reserve(cells.size());
  for (const quadrics::LeafCell& c : cells)
    if (c.kind != quadrics::CellKind::Empty) out.push_back(c);
  return out;
}

std::vector<quadrics::LeafCell> cut(const quadrics::Model& model, std::optional<double> level) {
  if (!level) return non_empty(model.leaves);
  if (!(*level >= 0) || !std::isfinite(*level))
    throw std::runtime_error("embree_quadrics: error level must be a finite number >= 0, got " +
                             std::to_string(*level));
  return non_empty(quadrics::cut_leaves(model, *level));
}

// The part of the cell's padded box where the quadric can vanish: the union of the subcells of
// a kGrid^3 grid on which F may reach 0. On a subcell with center x and half-extents h (local
// coordinates), F(x + e) = F(x) + grad F(x).e + e^T M3 e exactly, so
// |F(x + e) - F(x)| <= sum |g_a| h_a + sum |M_ab| h_a h_b; the bound is widened for rounding.
// Every root the kernel accepts lies on F = 0 inside the padded box, hence inside this box,
// which is usually a thin slab of the cell: Embree then culls most rays that cross the cell
// but not its surface, before calling the kernel.
quadrics::Box3 surface_box(const quadrics::LeafCell& cell) {
  constexpr int kGrid = 8;
  constexpr double inf = std::numeric_limits<double>::infinity();
  const quadrics::PaddedBox pb = quadrics::padded_box(cell.box);
  const quadrics::Quadric& q = cell.quadric;
  const auto& c = q.c;
  const double m[3][3] = {{c[0], c[1], c[2]}, {c[1], c[4], c[5]}, {c[2], c[5], c[7]}};
  double step[3], h[3];
  for (int a = 0; a < 3; ++a) {
    step[a] = (pb.hi[a] - pb.lo[a]) / kGrid;
    h[a] = 0.5 * step[a] * cell.frame.inv_scale * (1 + 1e-6);
  }
  double curvature = 0;  // sum |M_ab| h_a h_b
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) curvature += std::abs(m[a][b]) * h[a] * h[b];
  quadrics::Box3 out;
  out.lo = {inf, inf, inf};
  out.hi = {-inf, -inf, -inf};
  auto edge = [&](int a, int i) { return i == kGrid ? pb.hi[a] : pb.lo[a] + i * step[a]; };
  for (int i = 0; i < kGrid; ++i)
    for (int j = 0; j < kGrid; ++j)
      for (int k = 0; k < kGrid; ++k) {
        const int idx[3] = {i, j, k};
        std::array<double, 3> p;
        for (int a = 0; a < 3; ++a) p[a] = pb.lo[a] + (idx[a] + 0.5) * step[a];
        const auto x = cell.frame.to_local(p);
        const double f = q.eval(x[0], x[1], x[2]);
        const auto g = q.gradient(x[0], x[1], x[2]);
        // Rounding in f: a few ulps of its terms' magnitudes.
        double terms = std::abs(c[9]);
        for (int a = 0; a < 3; ++a) {
          terms += 2 * std::abs(c[a == 0 ? 3 : (a == 1 ? 6 : 8)] * x[a]);
          for (int b = 0; b < 3; ++b) terms += std::abs(m[a][b] * x[a] * x[b]);
        }
        const double reach = (std::abs(g[0]) * h[0] + std::abs(g[1]) * h[1] +
                              std::abs(g[2]) * h[2] + curvature) * (1 + 1e-6) + 1e-9 * terms;
        if (!(std::abs(f) <= reach)) continue;
        for (int a = 0; a < 3; ++a) {
          out.lo[a] = std::min(out.lo[a], edge(a, idx[a]));
          out.hi[a] = std::max(out.hi[a], edge(a, idx[a] + 1));
        }
      }
  if (out.lo[0] > out.hi[0]) {  // F != 0 in the whole box: no hit; any valid box will do
    for (int a = 0; a < 3; ++a) out.lo[a] = out.hi[a] = cell.box.center(a);
  }
  return out;
}

void validate(const quadrics::ModelTransform& t) {
  if (!(t.scale > 0) || !std::isfinite(t.scale))
    throw std::runtime_error("embree_quadrics: model transform scale must be finite and > 0, got " +
                             std::to_string(t.scale));
  for (double o : t.offset)
    if (!std::isfinite(o))
      throw std::runtime_error("embree_quadrics: model transform offset is not finite");
}

void throw_if_embree_failed(RTCDevice device, const char* what) {
  const RTCError code = rtcGetDeviceError(device);
  if (code != RTC_ERROR_NONE)
    throw std::runtime_error(std::string("embree_quadrics: ") + what + " failed (Embree error " +
                             std::to_string(int(code)) + ")");
}

}  // namespace

QuadricGeometry::QuadricGeometry(RTCDevice device, std::span<const quadrics::LeafCell> cells,
                                 const quadrics::ModelTransform& transform)
    : QuadricGeometry(device, non_empty(cells), transform) {}

QuadricGeometry::QuadricGeometry(RTCDevice device, std::vector<quadrics::LeafCell>&& cells,
                                 const quadrics::ModelTransform& transform)
    : data_(std::make_unique<GeometryData>()) {
  validate(transform);
  std::erase_if(cells, [](const quadrics::LeafCell& c) { return c.kind == quadrics::CellKind::Empty; });
  if (cells.size() > std::numeric_limits<unsigned>::max())
    throw std::runtime_error("embree_quadrics: too many cells for one Embree geometry");
  data_->cells = std::move(cells);
  data_->padded_boxes.reserve(data_->cells.size());
  for (const quadrics::LeafCell& c : data_->cells)
    data_->padded_boxes.push_back(quadrics::padded_box(c.box));
  data_->surface_boxes.reserve(data_->cells.size());
  for (const quadrics::LeafCell& c : data_->cells) data_->surface_boxes.push_back(surface_box(c));
  data_->transform = transform;
  data_->inv_scale = 1.0 / transform.scale;
  create(device);
}

QuadricGeometry::QuadricGeometry(RTCDevice device, const quadrics::Model& model,
                                 std::optional<double> error_level)
    : QuadricGeometry(device, cut(model, error_level), model.transform) {}

QuadricGeometry::QuadricGeometry(RTCDevice device, const std::filesystem::path& qsm_path,
                                 std::optional<double> error_level)
    : QuadricGeometry(device, quadrics::load_model(qsm_path), error_level) {}

void QuadricGeometry::create(RTCDevice device) {
  if (!device) throw std::runtime_error("embree_quadrics: null RTCDevice");
  geometry_ = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_USER);
  if (!geometry_) {
    throw_if_embree_failed(device, "rtcNewGeometry(RTC_GEOMETRY_TYPE_USER)");
    throw std::runtime_error("embree_quadrics: rtcNewGeometry(RTC_GEOMETRY_TYPE_USER) failed");
  }
  rtcSetGeometryUserPrimitiveCount(geometry_, unsigned(data_->cells.size()));
  rtcSetGeometryUserData(geometry_, data_.get());
  rtcSetGeometryBoundsFunction(geometry_, &callbacks::bounds, data_.get());
  rtcSetGeometryIntersectFunction(geometry_, &callbacks::intersect);
  rtcSetGeometryOccludedFunction(geometry_, &callbacks::occluded);
  rtcSetGeometryMask(geometry_, data_->mask);
  rtcCommitGeometry(geometry_);
  try {
    throw_if_embree_failed(device, "creating the quadric user geometry");
  } catch (...) {
    rtcReleaseGeometry(geometry_);
    geometry_ = nullptr;
    throw;
  }
}

QuadricGeometry::~QuadricGeometry() {
  if (geometry_) rtcReleaseGeometry(geometry_);
}

QuadricGeometry::QuadricGeometry(QuadricGeometry&& other) noexcept
    : data_(std::move(other.data_)), geometry_(std::exchange(other.geometry_, nullptr)) {}

QuadricGeometry& QuadricGeometry::operator=(QuadricGeometry&& other) noexcept {
  if (this != &other) {
    if (geometry_) rtcReleaseGeometry(geometry_);
    data_ = std::move(other.data_);
    geometry_ = std::exchange(other.geometry_, nullptr);
  }
  return *this;
}

unsigned QuadricGeometry::attach(RTCScene scene) const { return rtcAttachGeometry(scene, geometry_); }

void QuadricGeometry::attach(RTCScene scene, unsigned geom_id) const {
  rtcAttachGeometryByID(scene, geometry_, geom_id);
}

void QuadricGeometry::set_mask(unsigned mask) {
  data_->mask = mask;
  rtcSetGeometryMask(geometry_, mask);
  rtcCommitGeometry(geometry_);
}

unsigned QuadricGeometry::mask() const { return data_->mask; }

std::span<const quadrics::LeafCell> QuadricGeometry::cells() const { return data_->cells; }

const quadrics::ModelTransform& QuadricGeometry::transform() const { return data_->transform; }

quadrics::Box3 QuadricGeometry::bounds() const {
  quadrics::Box3 out;
  if (data_->cells.empty()) return out;
  const double inf = std::numeric_limits<double>::infinity();
  out.lo = {inf, inf, inf};
  out.hi = {-inf, -inf, -inf};
  const auto& t = data_->transform;
  for (const quadrics::LeafCell& c : data_->cells)
    for (int a = 0; a < 3; ++a) {
      out.lo[a] = std::min(out.lo[a], c.box.lo[a] * t.scale + t.offset[a]);
      out.hi[a] = std::max(out.hi[a], c.box.hi[a] * t.scale + t.offset[a]);
    }
  return out;
}

}  // namespace embree_quadrics
