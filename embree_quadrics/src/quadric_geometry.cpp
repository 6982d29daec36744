#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include "embree_quadrics/embree_quadrics.hpp"
#include "geometry_data.hpp"
#include "util/error.hpp"

namespace embree_quadrics {
namespace {

// Where a cell's quadric can vanish: a conservative test on sub-boxes of its padded box. On a
// box with center x and half-extents h (local coordinates), F(x + e) = F(x) + grad F(x).e +
// e^T M3 e exactly, so |F(x + e) - F(x)| <= sum |g_a| h_a + sum |M_ab| h_a h_b; the bound is
// widened for rounding (in the box's size and in F's terms).
class SurfaceBounder {
 public:
  explicit SurfaceBounder(const quadrics::core::ClippedQuadric& cell) : cell_(cell) {
    const auto& c = cell.quadric.c;
    const double m[3][3] = {{c[0], c[1], c[2]}, {c[1], c[4], c[5]}, {c[2], c[5], c[7]}};
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) abs_m_[a][b] = std::abs(m[a][b]);
  }

  // The union of the depth-`depth` octree sub-boxes of the cell's padded box on which F may
  // reach 0 (refining only those that may), or a point box when F != 0 on all of it.
  quadrics::Box3 surface_box(int depth) {
    constexpr double inf = std::numeric_limits<double>::infinity();
    out_.lo = {inf, inf, inf};
    out_.hi = {-inf, -inf, -inf};
    const quadrics::Box3 pb = quadrics::core::padded_box(cell_.box);
    refine(pb.lo, pb.hi, depth);
    if (out_.lo[0] > out_.hi[0])  // no hit is possible; any valid box will do
      for (int a = 0; a < 3; ++a) out_.lo[a] = out_.hi[a] = cell_.box.center(a);
    return out_;
  }

 private:
  using Vec = quadrics::Vec3;

  bool may_vanish(const Vec& lo, const Vec& hi) const {
    const quadrics::core::Quadric& q = cell_.quadric;
    Vec p, h;
    for (int a = 0; a < 3; ++a) {
      p[a] = 0.5 * (lo[a] + hi[a]);
      h[a] = 0.5 * (hi[a] - lo[a]) * cell_.frame.inv_scale * (1 + 1e-6);
    }
    const Vec x = cell_.frame.to_local(p);
    const double f = q.eval(x[0], x[1], x[2]);
    const Vec g = q.gradient(x[0], x[1], x[2]);
    double reach = 0, terms = std::abs(q.c[9]);
    const double lin[3] = {q.c[3], q.c[6], q.c[8]};
    for (int a = 0; a < 3; ++a) {
      reach += std::abs(g[a]) * h[a];
      terms += 2 * std::abs(lin[a] * x[a]);
      for (int b = 0; b < 3; ++b) {
        reach += abs_m_[a][b] * h[a] * h[b];
        terms += abs_m_[a][b] * std::abs(x[a] * x[b]);
      }
    }
    return std::abs(f) <= reach * (1 + 1e-6) + 1e-9 * terms;
  }

  bool inside_out(const Vec& lo, const Vec& hi) const {
    return (lo[0] >= out_.lo[0]) & (lo[1] >= out_.lo[1]) & (lo[2] >= out_.lo[2]) &
           (hi[0] <= out_.hi[0]) & (hi[1] <= out_.hi[1]) & (hi[2] <= out_.hi[2]);
  }

  void refine(const Vec& lo, const Vec& hi, int depth) {
    if (inside_out(lo, hi) || !may_vanish(lo, hi)) return;  // nothing to add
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
      refine(clo, chi, depth - 1);
    }
  }

  const quadrics::core::ClippedQuadric& cell_;
  double abs_m_[3][3];
  quadrics::Box3 out_;
};

// Octree depth of the surface test: 2^-6 of the cell per axis. Every root the kernel accepts
// lies on F = 0 inside the padded box, hence inside this box, which is usually a thin slab of
// the cell: Embree then culls most rays that cross the cell but not its surface.
constexpr int kSurfaceBoxDepth = 6;

quadrics::Box3 surface_box(const quadrics::core::ClippedQuadric& cell) {
  return SurfaceBounder(cell).surface_box(kSurfaceBoxDepth);
}

void throw_if_embree_failed(RTCDevice device, const char* what) {
  const RTCError code = rtcGetDeviceError(device);
  if (code != RTC_ERROR_NONE)
    quadrics::fail("embree_quadrics",
                   std::string(what) + " failed (Embree error " + std::to_string(int(code)) + ")");
}

}  // namespace

QuadricGeometry::QuadricGeometry(RTCDevice device,
                                 std::shared_ptr<const quadrics::core::CellSet> cells)
    : data_(std::make_unique<GeometryData>()) {
  if (!cells) quadrics::fail("embree_quadrics", "null cell set");
  if (cells->size() > std::numeric_limits<unsigned>::max())
    quadrics::fail("embree_quadrics", "too many cells for one Embree geometry");
  data_->cell_set = std::move(cells);
  const quadrics::core::CellSet& set = *data_->cell_set;
  data_->cells = set.cells().data();
  data_->padded_boxes = set.padded_boxes().data();
  data_->surface_boxes.reserve(set.size());
  for (const quadrics::core::LeafCell& c : set.cells())
    data_->surface_boxes.push_back(surface_box(c.surface));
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
  return data_->cell_set->transform();
}

std::size_t QuadricGeometry::memory_bytes() const {
  return data_->surface_boxes.capacity() * sizeof(quadrics::Box3);
}

quadrics::Box3 QuadricGeometry::bounds() const { return data_->cell_set->input_bounds(); }

}  // namespace embree_quadrics
