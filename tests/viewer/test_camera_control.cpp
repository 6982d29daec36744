// Orbit, pan and zoom (viewer/src/camera_control.cpp).
#include <gtest/gtest.h>

#include <cmath>

#include "viewer/camera_control.hpp"

namespace quadrics::viewer {
namespace {

renderer::CameraDesc home() {
  renderer::CameraDesc d;
  d.eye = Vec3(0, 0, 5);
  d.look_at = Vec3(0, 0, 0);
  return d;
}

double distance(const renderer::CameraDesc& c) { return (*c.eye - *c.look_at).norm(); }

TEST(CameraControl, YawTurnsAboutUpKeepingTheDistance) {
  CameraControl c(home());
  c.orbit(90, 0);
  EXPECT_NEAR(c.camera().eye->x(), 5, 1e-12);
  EXPECT_NEAR(c.camera().eye->z(), 0, 1e-12);
  EXPECT_NEAR(distance(c.camera()), 5, 1e-12);
  EXPECT_EQ(*c.camera().look_at, Vec3(0, 0, 0));
}

TEST(CameraControl, PitchRaisesTheEyeAndStopsShortOfThePole) {
  CameraControl c(home());
  c.orbit(0, 30);
  EXPECT_NEAR(c.camera().eye->y(), 5 * std::sin(M_PI / 6), 1e-12);
  EXPECT_NEAR(distance(c.camera()), 5, 1e-12);
  c.orbit(0, 200);
  const double elevation = std::asin(c.camera().eye->y() / 5) * 180 / M_PI;
  EXPECT_NEAR(elevation, 89, 1e-9);
  c.orbit(0, -400);
  EXPECT_NEAR(std::asin(c.camera().eye->y() / 5) * 180 / M_PI, -89, 1e-9);
}

TEST(CameraControl, PanMovesEyeAndTargetTogether) {
  CameraControl c(home());
  c.pan(0.5, 0);  // the scene moves right: the camera left (-x seen from +z)
  EXPECT_LT(c.camera().eye->x(), 0);
  EXPECT_NEAR(c.camera().eye->x(), c.camera().look_at->x(), 1e-12);
  EXPECT_NEAR(distance(c.camera()), 5, 1e-12);
  // Half a view height at distance 5 with a 40 degree field.
  EXPECT_NEAR(c.camera().eye->x(), -0.5 * 2 * 5 * std::tan(20 * M_PI / 180), 1e-12);
  c.pan(0, 0.25);
  EXPECT_LT(c.camera().eye->y(), 0);
}

TEST(CameraControl, ZoomScalesTheDistanceAndResetGoesHome) {
  CameraControl c(home());
  c.zoom(0.5);
  EXPECT_NEAR(distance(c.camera()), 2.5, 1e-12);
  c.zoom(0);  // refused
  c.zoom(-1);
  EXPECT_NEAR(distance(c.camera()), 2.5, 1e-12);
  c.orbit(10, 10);
  c.reset();
  EXPECT_EQ(*c.camera().eye, *home().eye);
}

}  // namespace
}  // namespace quadrics::viewer
