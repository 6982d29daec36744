#pragma once
// The reference back end (`render --tracer kdtree`): each quadrics surface traced by walking
// its model's kD-tree (kdtree_tracer.hpp), planes intersected analytically, the nearest hit
// kept. Scenes with meshes or spheres are rejected: the reference only knows quadrics. Cost is
// linear in the number of surfaces (no top-level BVH), fine for the few objects it is for.
#include <memory>
#include <vector>

#include "renderer/tracer.hpp"
#include "renderer/world.hpp"

namespace quadrics::renderer {

class KdTreeSceneTracer final : public Tracer {
 public:
  // Throws quadrics::Error naming the first unsupported object. `world` must outlive this.
  explicit KdTreeSceneTracer(const World& world);
  ~KdTreeSceneTracer() override;

  void intersect(const WorldRayPacket& rays, WorldHitPacket& hits) const override;
  void occluded(const WorldRayPacket& rays, std::array<bool, kLanes>& blocked) const override;
  std::string name() const override { return "kdtree (reference, single rays)"; }
  double build_seconds() const override { return 0; }

  struct Placed;  // one surface with its tracer and transforms

 private:
  struct Nearest;
  bool trace(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double tnear, double tfar,
             bool any, Nearest* nearest) const;

  const World& world_;
  std::vector<std::unique_ptr<Placed>> placed_;
};

}  // namespace quadrics::renderer
