#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <limits>
#include <mutex>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "embree_quadrics/embree_quadrics.hpp"
#include "geometry_data.hpp"
#include "quadric_core/box_sign.hpp"
#include "util/error.hpp"

namespace embree_quadrics {
namespace {

// Where the surface can lie in cell k: a conservative test (quadric_core/box_sign.hpp) on
// octree sub-boxes of the box the kernel searches (the padded box for a clipped cell, the box
// itself for a blended one). A clipped cell may vanish on a sub-box where its F may; the blend
// where the quadrics weighing on the sub-box do not all keep one strict sign on it, or it is
// negative on a face of the root box (a cap). A quadric keeping a strict sign on a box keeps it
// on the box's children: only the cells undecided on the parent are bounded again.
class SurfaceBounder {
 public:
  SurfaceBounder(const quadrics::core::CellSet& set, std::uint32_t k) : set_(set), k_(k) {}

  // The union of the depth-`depth` sub-boxes on which the surface may lie (refining only those
  // that may), or a point box when it cannot lie anywhere in the cell.
  quadrics::Box3 surface_box(int depth) {
    constexpr double inf = std::numeric_limits<double>::infinity();
    out_.lo = {inf, inf, inf};
    out_.hi = {-inf, -inf, -inf};
    const quadrics::Box3& box = set_[k_].surface.box;
    const quadrics::Box3 searched = set_.blend() ? box : set_.padded_boxes()[k_];
    levels_.assign(std::size_t(depth) + 1, {});
    std::vector<CellSign> all{{k_, 0}};
    if (set_.blend())
      for (const std::uint32_t j : set_.blend()->neighbors(k_)) all.push_back({j, 0});
    refine(searched.lo, searched.hi, depth, all);
    if (out_.lo[0] > out_.hi[0])  // no hit is possible; any valid box will do
      for (int a = 0; a < 3; ++a) out_.lo[a] = out_.hi[a] = box.center(a);
    return out_;
  }

 private:
  using Vec = quadrics::Vec3;
  struct CellSign {
    std::uint32_t cell;
    int sign;  // strict sign on the box it was last bounded on, 0: may vanish there
  };

  // Whether the surface may lie in the box; for the blend, `here` receives the cells weighing
  // on it with their signs (those of `parent` kept, the undecided ones bounded again).
  bool may_vanish(const Vec& lo, const Vec& hi, std::span<const CellSign> parent,
                  std::vector<CellSign>& here) const {
    const quadrics::core::Blend* blend = set_.blend();
    if (!blend) return quadrics::core::strict_sign_on_box(set_[k_].surface, lo, hi) == 0;
    here.clear();
    bool undecided = false, positive = false, negative = false;
    for (const CellSign& c : parent) {
      if (!quadrics::core::weighs_on_box(*blend, c.cell, lo, hi)) continue;
      const int s =
          c.sign != 0 ? c.sign
                      : *quadrics::core::weighted_sign_on_box(*blend, set_.cells(), c.cell, lo, hi);
      here.push_back({c.cell, s});
      undecided |= s == 0, positive |= s > 0, negative |= s < 0;
    }
    if (undecided || (positive && negative)) return true;
    // f < 0 on a face of the root box is a cap (Blend::root_faces).
    if (negative) {
      const quadrics::Box3& box = set_[k_].surface.box;
      const unsigned faces = blend->root_faces(k_);
      for (int a = 0; a < 3; ++a)
        if (((faces >> (2 * a)) & 1 && lo[a] <= box.lo[a]) ||
            ((faces >> (2 * a + 1)) & 1 && hi[a] >= box.hi[a]))
          return true;
    }
    return false;
  }

  bool inside_out(const Vec& lo, const Vec& hi) const {
    return (lo[0] >= out_.lo[0]) & (lo[1] >= out_.lo[1]) & (lo[2] >= out_.lo[2]) &
           (hi[0] <= out_.hi[0]) & (hi[1] <= out_.hi[1]) & (hi[2] <= out_.hi[2]);
  }

  void refine(const Vec& lo, const Vec& hi, int depth, std::span<const CellSign> parent) {
    std::vector<CellSign>& here = levels_[std::size_t(depth)];
    if (inside_out(lo, hi) || !may_vanish(lo, hi, parent, here)) return;  // nothing to add
    if (depth == 0) {
      for (int a = 0; a < 3; ++a) {
        out_.lo[a] = std::min(out_.lo[a], lo[a]);
        out_.hi[a] = std::max(out_.hi[a], hi[a]);
      }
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
      refine(clo, chi, depth - 1, here);
    }
  }

  const quadrics::core::CellSet& set_;
  std::uint32_t k_;
  quadrics::Box3 out_;
  std::vector<std::vector<CellSign>> levels_;  // per depth: the cells weighing on its box
};

// Octree depth of the surface test: 2^-6 of the cell per axis. Every hit the kernel accepts
// lies on the surface inside the searched box, hence inside this box, which is usually a thin
// slab of the cell: Embree then culls most rays that cross the cell but not its surface.
constexpr int kSurfaceBoxDepth = 6;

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
  data_->surface_boxes.resize(set.size());
  // Each box depends on its cell alone: computed on every core, runs of 64 cells handed out in
  // order by an atomic counter (cells differ widely in cost), the same boxes for any split.
  // std::thread: the installed plugin needs Embree and Eigen only. One core took 1.3 s of the
  // 5M-point statue's 9,897 cells, most of the time from launch to its first image.
  constexpr std::size_t kRun = 64;
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::mutex error_mutex;
  const auto work = [&] {
    try {
      for (std::size_t begin; !failed && (begin = next.fetch_add(kRun)) < set.size();)
        for (std::size_t k = begin; k < std::min(begin + kRun, set.size()); ++k)
          data_->surface_boxes[k] =
              SurfaceBounder(set, std::uint32_t(k)).surface_box(kSurfaceBoxDepth);
    } catch (...) {
      const std::lock_guard<std::mutex> lock(error_mutex);
      error = std::current_exception();
      failed = true;
    }
  };
  const std::size_t threads = std::clamp<std::size_t>(
      set.size() / (4 * kRun), 1, std::max(1u, std::thread::hardware_concurrency()));
  std::vector<std::thread> workers;
  for (std::size_t t = 1; t < threads; ++t) workers.emplace_back(work);
  work();
  for (std::thread& w : workers) w.join();
  if (error) std::rethrow_exception(error);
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
  rtcSetGeometryUserPrimitiveCount(geometry_, unsigned(data_->cell_set->size()));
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

const std::shared_ptr<const quadrics::core::CellSet>& QuadricGeometry::cell_set() const {
  return data_->cell_set;
}

const quadrics::core::ModelTransform& QuadricGeometry::transform() const {
  return data_->transform;
}

std::size_t QuadricGeometry::memory_bytes() const {
  return data_->surface_boxes.capacity() * sizeof(quadrics::Box3);
}

quadrics::Box3 QuadricGeometry::bounds() const {
  quadrics::Box3 b;
  for (const quadrics::core::LeafCell& c : data_->cell_set->cells())
    if (c.surface.kind != quadrics::core::CellKind::Filler)
      b.extend(data_->transform.to_input(c.surface.box));
  return b;
}

}  // namespace embree_quadrics
