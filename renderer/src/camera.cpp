// The pinhole camera and the default framing (camera.hpp says what they promise).
#include "renderer/camera.hpp"

#include <cmath>
#include <stdexcept>

#include "util/error.hpp"

namespace quadrics::renderer {

namespace {
// A unit vector perpendicular to `up`, the "front" of a scene seen with that up vector: +z made
// perpendicular to up, or +x when up is along z.
Vec3 front_for(const Vec3& up) {
  const Vec3 u = up.normalized();
  Vec3 f = Vec3::UnitZ() - u.z() * u;
  if (f.norm() < 1e-6) f = Vec3::UnitX() - u.x() * u;
  return f.normalized();
}
}  // namespace

CameraDesc frame_bounds(CameraDesc camera, const Box3& bounds, double aspect) {
  if (camera.eye && camera.look_at) return camera;
  const bool empty = bounds.is_empty();
  const Vec3 center = empty ? Vec3(Vec3::Zero()) : Vec3(bounds.center());
  // Relative to the bounds alone, so a scene at any scale is framed alike (a floor of 1e-9 here
  // once put the eye of a scene smaller than that too far to see it). stableNorm: the plain
  // norm over- and underflows from about 1e154 and 1e-154. A point gets an arbitrary 1e-9.
  const double diagonal = empty ? 2.0 : bounds.size().stableNorm();
  const double radius = diagonal > 0 ? 0.5 * diagonal : 1e-9;
  if (!camera.look_at) camera.look_at = center;
  if (!camera.eye) {
    const Vec3 up = camera.up.normalized();
    const Vec3 front = front_for(up);
    const Vec3 right = up.cross(front).normalized();  // the viewer's right, seen from the front
    const Vec3 dir = (0.45 * right + 0.35 * up + 1.0 * front).normalized();
    // A sphere of radius r seen from distance r / sin(a) just fills a cone of half-angle a; the
    // narrower of the two half fields of view must hold it, with 5 % to spare.
    const double half_v = 0.5 * camera.fov * M_PI / 180;
    const double half_h = std::atan(std::tan(half_v) * aspect);
    const double half = std::min(half_v, half_h);
    camera.eye = *camera.look_at + dir * (1.05 * radius / std::sin(half));
  }
  return camera;
}

CameraDesc orbit(const CameraDesc& camera, double degrees) {
  CameraDesc c = camera;
  const Eigen::AngleAxisd turn(degrees * M_PI / 180, camera.up.normalized());
  c.eye = *camera.look_at + turn * (*camera.eye - *camera.look_at);
  return c;
}

// An orthonormal frame: forward toward look_at, right = forward x up, and up made perpendicular.
// A missing eye or look_at is a caller's bug (frame_bounds fills them), hence logic_error; the
// degenerate views are user input (scene files, --eye, --up).
Camera::Camera(const CameraDesc& desc, int width, int height) : width_(width), height_(height) {
  if (!desc.eye || !desc.look_at) throw std::logic_error("Camera: eye and look_at must be set");
  eye_ = *desc.eye;
  if (!eye_.allFinite()) fail("camera", "eye is not finite");
  if (!desc.look_at->allFinite()) fail("camera", "look_at is not finite");
  if (!desc.up.allFinite()) fail("camera", "up is not finite");
  forward_ = (*desc.look_at - eye_);
  if (!forward_.allFinite())
    fail("camera", "eye and look_at are too far apart (their difference overflows a double)");
  // stableNorm: the plain norm squares the components, which overflows from about 1e154.
  const double distance = forward_.stableNorm();
  if (!(distance > 0)) fail("camera", "eye and look_at coincide");
  forward_ /= distance;
  const double up_length = desc.up.stableNorm();
  if (!(up_length > 0)) fail("camera", "up is the zero vector");
  right_ = forward_.cross(desc.up / up_length);
  if (right_.norm() < 1e-9) fail("camera", "up is parallel to the view direction");
  right_.normalize();
  up_ = right_.cross(forward_);
  tan_half_ = std::tan(0.5 * desc.fov * M_PI / 180);
  aspect_ = double(width) / double(height);
}

}  // namespace quadrics::renderer
