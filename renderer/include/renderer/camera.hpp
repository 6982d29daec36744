#pragma once
// Pinhole camera and the framing rule shared by every input kind: the same bounds and the
// same explicit parameters give the same rays, whatever geometry is behind them.
#include <Eigen/Geometry>

#include "renderer/scene_desc.hpp"

namespace quadrics::renderer {

// Fills in a missing eye and/or look_at: look_at = the bounds' center; the eye looks at it
// from the front-right-above direction (relative to `up`, +z is "front" when up is +y) at the
// distance where the bounding sphere just fits both fields of view.
CameraDesc frame_bounds(CameraDesc camera, const Box3& bounds, double aspect);

// The camera turned about the axis (look_at, up) by `degrees` (turntables).
CameraDesc orbit(const CameraDesc& camera, double degrees);

// Rays from one eye through the image plane, vertical field of view `desc.fov`.
class Camera {
 public:
  // `desc` must have eye and look_at (see frame_bounds). Throws quadrics::Error when eye and
  // look_at coincide or up is parallel to the view.
  Camera(const CameraDesc& desc, int width, int height);

  // Unit direction of the ray through image position (x, y) in pixels, (0, 0) being the top
  // left corner of the image and (width, height) the bottom right one.
  // Pixel (x, y) to [-1, 1] on both axes (y up), scaled by the half field of view's tangent,
  // times the aspect ratio horizontally (the fov is vertical). Inline: once per primary ray,
  // it was 4-6 % of a frame as a call.
  Eigen::Vector3d direction(double x, double y) const {
    const double sx = (2 * x / width_ - 1) * tan_half_ * aspect_;
    const double sy = (1 - 2 * y / height_) * tan_half_;
    return (forward_ + sx * right_ + sy * up_).normalized();
  }
  const Eigen::Vector3d& eye() const { return eye_; }
  const Eigen::Vector3d& forward() const { return forward_; }
  const Eigen::Vector3d& right() const { return right_; }
  const Eigen::Vector3d& up() const { return up_; }

 private:
  Eigen::Vector3d eye_, forward_, right_, up_;
  double tan_half_ = 0, aspect_ = 1;
  int width_ = 1, height_ = 1;
};

}  // namespace quadrics::renderer
