#pragma once
// What the integrator asks of a ray tracing back end: nearest hits and occlusion for packets
// of up to 16 rays (structure of arrays). Back ends: Embree (embree_tracer.hpp) and the
// kD-tree reference tracer (kdtree_scene_tracer.hpp).
#include <array>
#include <cstdint>
#include <string>

namespace quadrics::renderer {

constexpr int kLanes = 16;

struct RayPacket {
  std::array<bool, kLanes> valid{};
  std::array<float, kLanes> ox{}, oy{}, oz{}, dx{}, dy{}, dz{}, tnear{}, tfar{};
  bool coherent = false;  // primary rays: lets Embree use its coherent traversal
};

struct HitPacket {
  std::array<bool, kLanes> hit{};
  std::array<float, kLanes> t{};
  // World-space unit geometric normal, not flipped toward the ray.
  std::array<float, kLanes> nx{}, ny{}, nz{};
  std::array<float, kLanes> u{}, v{};
  std::array<std::uint32_t, kLanes> surface{};  // index into World::surfaces
  std::array<std::uint32_t, kLanes> prim{};     // quadrics: leaf cell index; mesh: triangle
};

class Tracer {
 public:
  virtual ~Tracer() = default;
  virtual void intersect(const RayPacket& rays, HitPacket& hits) const = 0;
  // blocked[i] = some surface lies on lane i within (tnear, tfar). Invalid lanes: false.
  virtual void occluded(const RayPacket& rays, std::array<bool, kLanes>& blocked) const = 0;
  virtual std::string name() const = 0;
  // Seconds spent building acceleration structures, and their memory in bytes (when known).
  virtual double build_seconds() const { return 0; }
  virtual std::size_t accel_bytes() const { return 0; }
  // Bytes of the tracer's own copies of the geometry (the plugin's per-cell arrays).
  virtual std::size_t geometry_bytes() const { return 0; }
};

}  // namespace quadrics::renderer
