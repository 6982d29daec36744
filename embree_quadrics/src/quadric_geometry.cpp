#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "embree_quadrics/embree_quadrics.hpp"
#include "geometry_data.hpp"
#include "quadric_core/box_sign.hpp"
#include "util/error.hpp"
#include "util/parallel_runs.hpp"

namespace embree_quadrics {
namespace {

using Vec = quadrics::Vec3;

// The union of the depth-`depth` octree sub-boxes of `box` on which the surface may lie,
// refining only those where it may (where it cannot, it cannot in their children either);
// empty when it lies nowhere. `may_lie(lo, hi)` is a conservative test on one sub-box; `known`
// skips it on `box` itself (the caller has made it).
template <class MayLie>
quadrics::Box3 surface_box(const quadrics::Box3& box, int depth, bool known, MayLie may_lie) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  quadrics::Box3 out;
  out.lo = {inf, inf, inf};
  out.hi = {-inf, -inf, -inf};
  auto inside_out = [&](const Vec& lo, const Vec& hi) {
    return (lo[0] >= out.lo[0]) & (lo[1] >= out.lo[1]) & (lo[2] >= out.lo[2]) &
           (hi[0] <= out.hi[0]) & (hi[1] <= out.hi[1]) & (hi[2] <= out.hi[2]);
  };
  auto refine = [&](auto& self, const Vec& lo, const Vec& hi, int level, bool tested) -> void {
    if (inside_out(lo, hi) || (!tested && !may_lie(lo, hi))) return;  // nothing to add
    if (level == 0) {
      for (int a = 0; a < 3; ++a) out.lo[a] = std::min(out.lo[a], lo[a]);
      for (int a = 0; a < 3; ++a) out.hi[a] = std::max(out.hi[a], hi[a]);
      return;
    }
    const Vec mid = {0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.5 * (lo[2] + hi[2])};
    for (int child = 0; child < 8; ++child) {
      Vec clo, chi;
      for (int a = 0; a < 3; ++a) {
        const bool upper = (child >> a) & 1;
        clo[a] = upper ? mid[a] : lo[a];
        chi[a] = upper ? hi[a] : mid[a];
      }
      self(self, clo, chi, level - 1, false);
    }
  };
  refine(refine, box.lo, box.hi, depth, known && depth > 0);
  return out;
}

// A clipped cell's padded box, where its F may vanish (quadric_core/box_sign.hpp).
quadrics::Box3 cell_surface_box(const quadrics::core::CellSet& set, std::uint32_t k, int depth) {
  const quadrics::core::ClippedQuadric& cell = set[k].surface;
  return surface_box(set.padded_boxes()[k], depth, false, [&](const Vec& lo, const Vec& hi) {
    return quadrics::core::strict_sign_on_box(cell, lo, hi) == 0;
  });
}

// A blend's region, where the bounds of f do not keep one strict sign (region_sign_on_box), or
// a cap may lie (a jump face, or f < 0 on a root face). Blend::add_region has made the same test
// on the whole region to keep it, so the bounds start from its children.
quadrics::Box3 region_surface_box(const quadrics::core::CellSet& set,
                                  const quadrics::core::Blend::Region& region, int depth) {
  const quadrics::Box3& box = region.box;
  return surface_box(box, depth, true, [&](const Vec& lo, const Vec& hi) {
    const int sign = quadrics::core::region_sign_on_box(*set.blend(), set.cells(), region, lo, hi);
    if (sign == 0) return true;
    const unsigned caps = region.jump_faces | (sign < 0 ? region.root_faces : 0u);
    for (int a = 0; a < 3; ++a)
      if (((caps >> (2 * a)) & 1 && lo[a] <= box.lo[a]) ||
          ((caps >> (2 * a + 1)) & 1 && hi[a] >= box.hi[a]))
        return true;
    return false;
  });
}

// Octree depth of the surface test: 2^-6 of a clipped cell per axis; 2^-1 of a region (a
// fraction of its cell: deeper bounds cost twice the build per level for 2-3 % of tracing on
// the bunny and statue, whose rays region_may_hit drops cheaply). Every hit the kernel accepts
// lies on the surface inside the searched box, hence inside this box: Embree then culls most
// rays that cross the box but not its surface.
constexpr int kCellBoxDepth = 6;
constexpr int kRegionBoxDepth = 1;

void throw_if_embree_failed(RTCDevice device, const char* what) {
  const RTCError code = rtcGetDeviceError(device);
  if (code != RTC_ERROR_NONE)
    quadrics::fail("embree_quadrics",
                   std::string(what) + " failed (Embree error " + std::to_string(int(code)) + ")");
}

}  // namespace

QuadricGeometry::QuadricGeometry(RTCDevice device,
                                 std::shared_ptr<const quadrics::core::CellSet> cells)
    : QuadricGeometry(device, cells,
                      cells ? cells->transform() : quadrics::core::ModelTransform()) {}

QuadricGeometry::QuadricGeometry(RTCDevice device,
                                 std::shared_ptr<const quadrics::core::CellSet> cells,
                                 const quadrics::core::ModelTransform& placement)
    : data_(std::make_unique<GeometryData>()) {
  if (!cells) quadrics::fail("embree_quadrics", "null cell set");
  if (cells->size() > std::numeric_limits<unsigned>::max())
    quadrics::fail("embree_quadrics", "too many cells for one Embree geometry");
  data_->cell_set = std::move(cells);
  data_->transform = placement;
  const quadrics::core::CellSet& set = *data_->cell_set;
  data_->cells = set.cells().data();
  data_->padded_boxes = set.padded_boxes().data();
  // A blended set's primitives are its blend's regions, a clipped set's its cells.
  const quadrics::core::Blend* blend = set.blend();
  const std::size_t count = blend ? blend->regions().size() : set.size();
  std::vector<quadrics::Box3> boxes(count);
  // Each box depends on its primitive alone, so any split gives the same boxes. One core took
  // 1.3 s of the 5M-point statue's 9,897 cells, most of the time from launch to its first image.
  quadrics::util::parallel_runs(count, 64, [&](std::size_t i) {
    boxes[i] = blend ? region_surface_box(set, blend->region(std::uint32_t(i)), kRegionBoxDepth)
                     : cell_surface_box(set, std::uint32_t(i), kCellBoxDepth);
  });
  for (std::size_t i = 0; i < count; ++i) {
    if (boxes[i].lo[0] > boxes[i].hi[0]) {
      // No hit is possible: a region is left out; a cell keeps a point box (primID = cell).
      if (blend) continue;
      for (int a = 0; a < 3; ++a) boxes[i].lo[a] = boxes[i].hi[a] = set[i].surface.box.center(a);
    }
    data_->surface_boxes.push_back(boxes[i]);
    if (blend) data_->regions.push_back(std::uint32_t(i));
  }
  data_->surface_boxes.shrink_to_fit();
  data_->regions.shrink_to_fit();
  create(device);
}

QuadricGeometry::QuadricGeometry(RTCDevice device, std::span<const quadrics::core::LeafCell> cells,
                                 const quadrics::core::ModelTransform& transform)
    : QuadricGeometry(device, std::make_shared<const quadrics::core::CellSet>(
                                  std::vector<quadrics::core::LeafCell>(cells.begin(), cells.end()),
                                  transform)) {}

QuadricGeometry::QuadricGeometry(RTCDevice device, const quadrics::core::Model& model,
                                 std::optional<double> error_level)
    : QuadricGeometry(device, quadrics::core::CellSet::cut(model, error_level)) {}

QuadricGeometry::QuadricGeometry(RTCDevice device, const std::filesystem::path& qsm_path,
                                 std::optional<double> error_level)
    : QuadricGeometry(device, quadrics::core::load_model(qsm_path), error_level) {}

void QuadricGeometry::create(RTCDevice device) {
  if (!device) quadrics::fail("embree_quadrics", "null RTCDevice");
  geometry_ = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_USER);
  if (!geometry_) {
    throw_if_embree_failed(device, "rtcNewGeometry(RTC_GEOMETRY_TYPE_USER)");
    quadrics::fail("embree_quadrics", "rtcNewGeometry(RTC_GEOMETRY_TYPE_USER) failed");
  }
  rtcSetGeometryUserPrimitiveCount(geometry_, unsigned(data_->surface_boxes.size()));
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

unsigned QuadricGeometry::attach(RTCScene scene) const {
  return rtcAttachGeometry(scene, geometry_);
}

void QuadricGeometry::attach(RTCScene scene, unsigned geom_id) const {
  rtcAttachGeometryByID(scene, geometry_, geom_id);
}

void QuadricGeometry::set_mask(unsigned mask) {
  data_->mask = mask;
  rtcSetGeometryMask(geometry_, mask);
  rtcCommitGeometry(geometry_);
}

unsigned QuadricGeometry::mask() const { return data_->mask; }

std::span<const quadrics::core::LeafCell> QuadricGeometry::cells() const {
  return data_->cell_set->cells();
}

std::size_t QuadricGeometry::primitive_count() const { return data_->surface_boxes.size(); }

const std::shared_ptr<const quadrics::core::CellSet>& QuadricGeometry::cell_set() const {
  return data_->cell_set;
}

const quadrics::core::ModelTransform& QuadricGeometry::transform() const {
  return data_->transform;
}

std::size_t QuadricGeometry::memory_bytes() const {
  return data_->surface_boxes.capacity() * sizeof(quadrics::Box3) +
         data_->regions.capacity() * sizeof(std::uint32_t);
}

quadrics::Box3 QuadricGeometry::bounds() const {
  quadrics::Box3 b;
  for (const quadrics::core::LeafCell& c : data_->cell_set->cells())
    if (c.surface.kind != quadrics::core::CellKind::Filler)
      b.extend(data_->transform.to_input(c.surface.box));
  return b;
}

}  // namespace embree_quadrics
