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
