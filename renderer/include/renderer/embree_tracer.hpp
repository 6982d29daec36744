#pragma once
// The Embree back end: quadrics as embree_quadrics user geometry, meshes and planes as Embree
// triangles, spheres as Embree sphere points, instances as RTC_GEOMETRY_TYPE_INSTANCE
// (embree_tracer.cpp describes the scene's layout and how a hit maps back to its surface).
#include <atomic>
#include <memory>
#include <vector>

#include "embree_quadrics/embree_quadrics.hpp"
#include "renderer/tracer.hpp"
#include "renderer/world.hpp"

namespace quadrics::renderer {

// A World as one committed Embree scene. Immutable after construction: intersect() and occluded()
// are called from every render thread at once.
class EmbreeTracer final : public Tracer {
 public:
  // packet_width: 1 (rtcIntersect1), 4, 8 or 16 (rtcIntersect4/8/16). threads: Embree's build
  // threads (0 = all). `world` must outlive the tracer.
  EmbreeTracer(const World& world, int packet_width, int threads);
  ~EmbreeTracer() override;
  EmbreeTracer(const EmbreeTracer&) = delete;
  EmbreeTracer& operator=(const EmbreeTracer&) = delete;

  void intersect(const WorldRayPacket& rays, WorldHitPacket& hits) const override;
  void occluded(const WorldRayPacket& rays, std::array<bool, kLanes>& blocked) const override;
  std::string name() const override;
  double build_seconds() const override { return build_seconds_; }
  std::size_t accel_bytes() const override {
    return std::size_t(std::max<long long>(memory_->peak, 0));
  }
  std::size_t geometry_bytes() const override;

 private:
  // Bytes Embree holds now and at most, fed by its device memory monitor (monitor()).
  struct MemoryCounter {
    std::atomic<long long> current{0};
    std::atomic<long long> peak{0};
  };
  static bool monitor(void* counter, ssize_t bytes, bool post);

  void attach_prototype(std::uint32_t prototype);
  void attach_instances(RTCGeometry g, const std::vector<std::uint32_t>& surfaces);
  RTCGeometry make_geometry(const Prototype& p, bool render_frame);
  // Records that top-level geomID `geom_id` is World::surfaces[surface].
  void add_surface_id(unsigned geom_id, std::uint32_t surface);
  // Lane `lane` of `hits` from Embree's hit fields: the surface from the top-level ID (instID if
  // valid, else geomID), Ng taken to world space and normalized; a miss when geom_id is invalid.
  void resolve(WorldHitPacket& hits, int lane, unsigned geom_id, unsigned inst_id, float t,
               float ngx, float ngy, float ngz, float u, float v, unsigned prim) const;

  const World& world_;
  int width_;
  std::unique_ptr<MemoryCounter> memory_;  // outlives the device: Embree reports frees to it
  embree_quadrics::Device device_;
  std::vector<embree_quadrics::QuadricGeometry> quadrics_;  // outlive the scenes below
  std::vector<RTCGeometry> geometries_;                     // other geometries (one ref each)
  std::vector<RTCScene> prototype_scenes_;                  // one per instanced prototype
  RTCScene scene_ = nullptr;                                // the top level
  std::vector<std::uint32_t> surface_of_geom_;  // top-level geomID -> World::surfaces index
  double build_seconds_ = 0;
};

}  // namespace quadrics::renderer
