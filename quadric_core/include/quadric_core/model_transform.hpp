#pragma once
#include <cmath>
#include <stdexcept>
#include <string>

#include "quadric_core/vecmath.hpp"
#include "util/error.hpp"

namespace quadrics::core {

// The map between a model's normalized frame (the unit cube holding the cloud, where cells and
// quadrics live) and the input cloud's coordinates: input = normalized * scale + offset. The
// scale is uniform and positive, so ray parameters t are the same in both frames and normals
// keep their direction. Every conversion goes through here, so all consumers (the plugin, the
// tracers, the renderer, the polygonizer) map points with the same roundings.
class ModelTransform {
 public:
  ModelTransform() = default;
  // Throws std::runtime_error unless scale is finite and > 0 and the offset finite.
  ModelTransform(double scale, const Vec3& offset) : scale_(scale), offset_(offset) {
    if (!(scale > 0) || !std::isfinite(scale))
      fail("model transform", "scale must be finite and > 0, got " + std::to_string(scale));
    if (!offset.allFinite()) fail("model transform", "offset is not finite");
    inv_scale_ = 1.0 / scale;
  }

  double scale() const { return scale_; }
  double inv_scale() const { return inv_scale_; }
  const Vec3& offset() const { return offset_; }

  // Coordinate `axis` of a point, input -> normalized and back.
  double to_normalized(double x, int axis) const { return (x - offset_[axis]) * inv_scale_; }
  double to_input(double x, int axis) const { return x * scale_ + offset_[axis]; }
  Vec3 to_normalized(const Vec3& p) const { return (p - offset_) * inv_scale_; }
  Vec3 to_input(const Vec3& p) const { return p * scale_ + offset_; }
  double direction_to_normalized(double d) const { return d * inv_scale_; }
  Vec3 direction_to_normalized(const Vec3& d) const { return d * inv_scale_; }
  Ray to_normalized(const Ray& r) const {
    return {to_normalized(r.origin), direction_to_normalized(r.direction)};
  }
  Box3 to_input(const Box3& b) const { return {to_input(b.lo), to_input(b.hi)}; }

  bool operator==(const ModelTransform& t) const {
    return scale_ == t.scale_ && offset_ == t.offset_;
  }

 private:
  double scale_ = 1.0;
  Vec3 offset_ = Vec3::Zero();
  double inv_scale_ = 1.0;
};

}  // namespace quadrics::core
