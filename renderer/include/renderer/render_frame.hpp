#pragma once
// The render frame: the world translated and scaled so that the scene's bounds are centred at the
// origin with a diagonal in [1/2, 1). Tracers get their rays there, so Embree's float rays and
// BVH (which refuses rays starting, and drops primitives lying, beyond about 1.8e18, and loses
// detail near float's limits) and the integrator's offsets (shadow and AO rays leave 1e-4 of the
// diagonal off their surface) work at O(1) magnitudes whatever the scale of the scene. What the
// user sees in world units (the camera, lights, the depth channel) is mapped at the frame's edge.
#include <cmath>

#include "quadric_core/model_transform.hpp"
#include "renderer/scene_desc.hpp"

namespace quadrics::renderer {

// The largest coordinate a ray may start at in the render frame: Embree refuses (asserts on)
// ray origins beyond about 1.8e18, and float rays lose all precision long before.
inline constexpr double kRenderFrameLimit = 1e18;

// A uniform scale and a translation, p -> p * scale + offset with scale > 0. Named after its
// direction: `render_from_world.point(p)` maps a world point p to the render frame.
class Similarity {
 public:
  Similarity() = default;
  Similarity(double scale, const Vec3& offset) : scale_(scale), offset_(offset) {}

  // The map taking `bounds` to the render frame: centred at the origin and scaled by the power of
  // two that brings the diagonal into [1/2, 1) (exact in binary floating point, so the scale
  // itself adds no rounding). A translation alone when the box is a point (or too small or large
  // for its power of two to be a double); the identity when it is empty.
  static Similarity normalizing(const Box3& bounds) {
    if (bounds.is_empty()) return {};
    const Vec3 center = 0.5 * bounds.lo + 0.5 * bounds.hi;  // no overflow near DBL_MAX
    const double diagonal = bounds.size().stableNorm();     // the plain norm overflows from 1e154
    int exponent = 0;
    std::frexp(diagonal, &exponent);  // diagonal = m 2^exponent, m in [1/2, 1); 0 for a point
    double scale = std::ldexp(1.0, -exponent);
    if (!std::isfinite(diagonal) || !std::isfinite(scale) || !(scale > 0)) scale = 1;
    return {scale, -center * scale};
  }

  double scale() const { return scale_; }
  const Vec3& offset() const { return offset_; }

  Vec3 point(const Vec3& p) const { return p * scale_ + offset_; }
  double length(double d) const { return d * scale_; }
  Similarity inverse() const { return {1 / scale_, -offset_ / scale_}; }
  // This map after `inner`.
  Similarity operator*(const Similarity& inner) const {
    return {scale_ * inner.scale_, point(inner.offset_)};
  }
  // This map after a model's map from its normalized frame to its input coordinates: where the
  // model's cells land when its input coordinates are this map's domain.
  core::ModelTransform operator*(const core::ModelTransform& inner) const {
    return core::ModelTransform(scale_ * inner.scale(), point(inner.offset()));
  }
  Affine affine() const {
    Affine a = Affine::Identity();
    a.linear() *= scale_;
    a.translation() = offset_;
    return a;
  }

 private:
  double scale_ = 1;
  Vec3 offset_ = Vec3::Zero();
};

}  // namespace quadrics::renderer
