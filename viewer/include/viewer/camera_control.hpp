#pragma once
// Orbit, pan and zoom of a look-at camera, as the mouse and the script drive them. The up
// vector never changes (a turntable: the scene's up stays up), so the lighting and the ground,
// which follow it, do not move with the view.
#include "renderer/scene_desc.hpp"

namespace quadrics::viewer {

class CameraControl {
 public:
  // `home` must have eye and look_at (renderer::frame_bounds fills them).
  explicit CameraControl(const renderer::CameraDesc& home);

  const renderer::CameraDesc& camera() const { return camera_; }
  void set(const renderer::CameraDesc& camera);  // eye and look_at must be set
  void reset() { camera_ = home_; }

  // Turns the eye about look_at: `yaw` degrees about the up axis, `pitch` degrees about the
  // view's right axis (positive: the eye rises). Pitch stops 1 degree short of the poles.
  void orbit(double yaw, double pitch);
  // Moves eye and look_at together so that the scene at the look_at distance moves (dx, dy)
  // view heights on screen (positive: right and up).
  void pan(double dx, double dy);
  // Scales the eye's distance to look_at by `factor` (> 0; < 1 comes closer).
  void zoom(double factor);

 private:
  renderer::CameraDesc home_, camera_;
};

}  // namespace quadrics::viewer
