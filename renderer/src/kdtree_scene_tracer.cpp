// The reference back end: each ray tested against every surface in turn, quadrics through their
// model's KdTreeTracer and planes analytically, in the surface's object space. Rays come in the
// render frame (World::render_from_world) and go to object space, in double, by the affine
// inverse of render_from_world * placement, their directions by the linear part alone and not
// renormalized, so the ray parameter t is the same in both spaces and hits from different
// surfaces compare directly.
#include "renderer/kdtree_scene_tracer.hpp"

#include <limits>
#include <map>

#include "quadric_core/kdtree_tracer.hpp"
#include "util/error.hpp"

namespace quadrics::renderer {

// A surface as this tracer sees it: how world rays reach its object space and its normals come
// back. Quadrics: object space is the model's input frame. Planes: the frame in which the
// surface is the square [-h, h]^2 of y = 0.
struct KdTreeSceneTracer::Placed {
  std::uint32_t surface = 0;
  ShapeType type = ShapeType::Plane;
  Affine to_object = Affine::Identity();
  Eigen::Matrix3d normal_to_world = Eigen::Matrix3d::Identity();
  double half_size = 0;  // plane: the square [-h, h]^2 of y = 0 in object space
  std::shared_ptr<const core::KdTreeTracer> kdtree;  // quadrics (shared by a prototype's surfaces)
};

// The nearest hit found so far, in world space (normal not yet normalized).
struct KdTreeSceneTracer::Nearest {
  double t = std::numeric_limits<double>::infinity();
  Eigen::Vector3d normal{0, 0, 0};
  std::uint32_t surface = 0, prim = 0;
  double u = 0, v = 0;
};

namespace {

// Where an error about surface s is: the scene file and the object's JSON path, or the file alone
// when the input was a single model or mesh (whose object is named by the file itself).
std::string where(const World& world, const Surface& s) {
  return s.path == world.name ? world.name : world.name + ": " + s.path;
}

// Planes are baked into world space, so their square's frame is recovered from the corners of
// plane_mesh (world.cpp): vertices 0 and 2 are opposite corners, 1 - 0 and 3 - 0 the edges along
// the plane's x and z. Assumes the baked square is still a square (a rigid placement, uniformly
// scaled, as --ground's).
void place_plane(const Prototype& p, const Affine& world_from_render,
                 KdTreeSceneTracer::Placed& pl) {
  const auto& a = p.mesh.vertices[0];
  const auto& c = p.mesh.vertices[2];
  const Eigen::Vector3d origin =
      0.5 * (Eigen::Vector3d(a[0], a[1], a[2]) + Eigen::Vector3d(c[0], c[1], c[2]));
  const auto& b = p.mesh.vertices[1];
  const Eigen::Vector3d ex = Eigen::Vector3d(b[0], b[1], b[2]) - Eigen::Vector3d(a[0], a[1], a[2]);
  const auto& d = p.mesh.vertices[3];
  const Eigen::Vector3d ez = Eigen::Vector3d(d[0], d[1], d[2]) - Eigen::Vector3d(a[0], a[1], a[2]);
  Eigen::Matrix3d basis;
  basis.col(0) = ex.normalized();
  basis.col(2) = ez.normalized();
  basis.col(1) = ez.cross(ex).normalized();
  Affine to_world = Affine::Identity();
  to_world.linear() = basis;
  to_world.translation() = origin;
  pl.to_object = to_world.inverse() * world_from_render;
  pl.normal_to_world = basis;
  pl.half_size = 0.5 * ex.norm();
}

}  // namespace

// One KdTreeTracer per cell set (it builds its own node array), shared by the surfaces of every
// prototype that holds that set.
KdTreeSceneTracer::KdTreeSceneTracer(const World& world) : world_(world) {
  std::map<const core::CellSet*, std::shared_ptr<const core::KdTreeTracer>> tracers;
  const Affine world_from_render = world.render_from_world.inverse().affine();
  for (std::uint32_t si = 0; si < world.surfaces.size(); ++si) {
    const Surface& s = world.surfaces[si];
    const Prototype& p = world.prototypes[s.prototype];
    if (p.type != ShapeType::Quadrics && p.type != ShapeType::Plane)
      fail(where(world, s),
           std::string("--tracer kdtree traces only quadrics and plane objects, not ") +
               to_string(p.type) + " (use --tracer embree)");
    auto pl = std::make_unique<Placed>();
    pl->surface = si;
    pl->type = p.type;
    if (p.type == ShapeType::Quadrics) {
      auto& tracer = tracers[p.cells.get()];
      if (!tracer) tracer = std::make_shared<const core::KdTreeTracer>(*p.model, p.cells);
      pl->kdtree = tracer;
      pl->to_object = s.to_world.inverse() * world_from_render;
      pl->normal_to_world = s.normal_to_world;
      placed_.push_back(std::move(pl));
      continue;
    }
    place_plane(p, world_from_render, *pl);
    placed_.push_back(std::move(pl));
  }
}

KdTreeSceneTracer::~KdTreeSceneTracer() = default;

// The nearest hit on [tnear, tfar] over all surfaces into *nearest (each hit narrows tfar, so
// later surfaces only look closer), or with `any` whether one exists, returning at the first.
bool KdTreeSceneTracer::trace(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double tnear,
                              double tfar, bool any, Nearest* nearest) const {
  bool found = false;
  for (const auto& pl : placed_) {
    const Eigen::Vector3d lo = pl->to_object * o;
    const Eigen::Vector3d ld = pl->to_object.linear() * d;
    if (pl->kdtree) {
      const Ray ray{{lo.x(), lo.y(), lo.z()}, {ld.x(), ld.y(), ld.z()}};
      if (any) {
        if (pl->kdtree->occluded(ray, tnear, tfar)) return true;
        continue;
      }
      const auto hit = pl->kdtree->intersect(ray, tnear, tfar);
      if (!hit) continue;
      found = true;
      tfar = hit->t;
      nearest->t = hit->t;
      nearest->normal =
          pl->normal_to_world * Eigen::Vector3d(hit->normal[0], hit->normal[1], hit->normal[2]);
      nearest->surface = pl->surface;
      nearest->prim = hit->cell;
      nearest->u = hit->u, nearest->v = hit->v;
    } else {  // the plane y = 0 of the square's frame
      if (ld.y() == 0) continue;
      const double t = -lo.y() / ld.y();
      if (!(t >= tnear && t <= tfar)) continue;
      const Eigen::Vector3d q = lo + t * ld;
      if (std::abs(q.x()) > pl->half_size || std::abs(q.z()) > pl->half_size) continue;
      if (any) return true;
      found = true;
      tfar = t;
      nearest->t = t;
      nearest->normal = pl->normal_to_world * Eigen::Vector3d::UnitY();
      nearest->surface = pl->surface;
      nearest->prim = 0;
    }
  }
  return found;
}

void KdTreeSceneTracer::intersect(const WorldRayPacket& r, WorldHitPacket& h) const {
  for (int i = 0; i < kLanes; ++i) {
    const auto l = std::size_t(i);
    h.hit[l] = false;
    if (!r.valid[l]) continue;
    Nearest n;
    if (!trace({r.ox[l], r.oy[l], r.oz[l]}, {r.dx[l], r.dy[l], r.dz[l]}, r.tnear[l], r.tfar[l],
               false, &n))
      continue;
    const Eigen::Vector3d nn = n.normal.normalized();
    h.hit[l] = true;
    h.t[l] = float(n.t);
    h.nx[l] = float(nn.x()), h.ny[l] = float(nn.y()), h.nz[l] = float(nn.z());
    h.u[l] = float(n.u), h.v[l] = float(n.v);
    h.surface[l] = n.surface;
    h.prim[l] = n.prim;
  }
}

void KdTreeSceneTracer::occluded(const WorldRayPacket& r, std::array<bool, kLanes>& blocked) const {
  for (int i = 0; i < kLanes; ++i) {
    const auto l = std::size_t(i);
    blocked[l] = r.valid[l] && trace({r.ox[l], r.oy[l], r.oz[l]}, {r.dx[l], r.dy[l], r.dz[l]},
                                     r.tnear[l], r.tfar[l], true, nullptr);
  }
}

}  // namespace quadrics::renderer
