// Orbit, pan and zoom (camera_control.hpp).
#include "viewer/camera_control.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "renderer/camera.hpp"

namespace quadrics::viewer {

namespace {
constexpr double kDegree = M_PI / 180;

void check(const renderer::CameraDesc& c) {
  if (!c.eye || !c.look_at) throw std::logic_error("CameraControl: eye and look_at must be set");
}
}  // namespace

CameraControl::CameraControl(const renderer::CameraDesc& home) : home_(home), camera_(home) {
  check(home);
}

void CameraControl::set(const renderer::CameraDesc& camera) {
  check(camera);
  camera_ = camera;
}

void CameraControl::orbit(double yaw, double pitch) {
  camera_ = renderer::orbit(camera_, yaw);
  const Vec3 up = camera_.up.normalized();
  const Vec3 offset = *camera_.eye - *camera_.look_at;
  const double distance = offset.norm();
  if (!(distance > 0)) return;
  // The elevation above the plane perpendicular to up, kept within (-89, 89) degrees.
  const double elevation = std::asin(std::clamp(offset.dot(up) / distance, -1.0, 1.0));
  const double target = std::clamp(elevation + pitch * kDegree, -89 * kDegree, 89 * kDegree);
  const Vec3 right = up.cross(offset).normalized();
  if (!right.allFinite()) return;  // looking along up: no right axis to turn about
  // A rotation about `right` by +angle lowers the eye (right = up x offset); turn by -delta.
  const Eigen::AngleAxisd turn(-(target - elevation), right);
  camera_.eye = *camera_.look_at + turn * offset;
}

void CameraControl::pan(double dx, double dy) {
  const renderer::Camera cam(camera_, 1, 1);
  const double distance = (*camera_.look_at - *camera_.eye).norm();
  const double height = 2 * distance * std::tan(0.5 * camera_.fov * kDegree);
  const Vec3 shift = (-dx * cam.right() - dy * cam.up()) * height;
  camera_.eye = *camera_.eye + shift;
  camera_.look_at = *camera_.look_at + shift;
}

void CameraControl::zoom(double factor) {
  if (!(factor > 0) || !std::isfinite(factor)) return;
  camera_.eye = *camera_.look_at + (*camera_.eye - *camera_.look_at) * factor;
}

}  // namespace quadrics::viewer
