#pragma once
// What the integrator asks of a ray tracing back end: nearest hits and occlusion for packets
// of up to 16 rays (structure of arrays). Back ends: Embree (embree_tracer.hpp) and the
// kD-tree reference tracer (kdtree_scene_tracer.hpp).
#include <array>
#include <cstdint>
#include <string>

namespace quadrics::renderer {

// Lanes per packet: a 4x4 pixel block (render.cpp), Embree's widest packet (rtcIntersect16).
constexpr int kLanes = 16;

// Up to 16 rays in the render frame (World::render_from_world, render_frame.hpp: the world moved
// and scaled to O(1) magnitudes), one array per component as Embree's RTCRayN takes them; t is in
// that frame's units. Invalid lanes (pixels past the image's edge, lanes without a shadow ray) are
// not traced.
struct WorldRayPacket {
  std::array<bool, kLanes> valid{};
  std::array<float, kLanes> ox{}, oy{}, oz{}, dx{}, dy{}, dz{}, tnear{}, tfar{};
  bool coherent = false;  // primary rays: lets Embree use its coherent traversal
};

// The nearest hit per lane; fields other than `hit` are meaningful only where it is true.
struct WorldHitPacket {
  std::array<bool, kLanes> hit{};
  std::array<float, kLanes> t{};
  // World-space unit geometric normal (the render frame's too: a uniform scale and a
  // translation turn no direction), not flipped toward the ray.
  std::array<float, kLanes> nx{}, ny{}, nz{};
  std::array<float, kLanes> u{}, v{};  // triangles: barycentric; quadrics: the kernel's u, v
  std::array<std::uint32_t, kLanes> surface{};  // index into World::surfaces
  std::array<std::uint32_t, kLanes> prim{};     // quadrics: leaf cell index; mesh: triangle
};

// Implementations are immutable once built and called from every render thread at once.
class Tracer {
 public:
  virtual ~Tracer() = default;
  virtual void intersect(const WorldRayPacket& rays, WorldHitPacket& hits) const = 0;
  // blocked[i] = some surface lies on lane i within (tnear, tfar). Invalid lanes: false.
  virtual void occluded(const WorldRayPacket& rays, std::array<bool, kLanes>& blocked) const = 0;
  virtual std::string name() const = 0;
  // Seconds spent building acceleration structures, and their memory in bytes (when known).
  virtual double build_seconds() const { return 0; }
  virtual std::size_t accel_bytes() const { return 0; }
  // Bytes the tracer keeps of its own beside the shared cells (the plugin's surface boxes).
  virtual std::size_t geometry_bytes() const { return 0; }
};

}  // namespace quadrics::renderer
