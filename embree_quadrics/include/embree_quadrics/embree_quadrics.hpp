#pragma once
// embree_quadrics: clipped-quadric models as Embree 3 user geometry.
// (Outline written by the integrator; the plugin author owns and documents this header.)
#include <embree3/rtcore.h>

#include <filesystem>
#include <optional>
#include <span>
#include <vector>

#include "quadric_core/leaf_cell.hpp"
#include "quadric_core/model.hpp"

namespace embree_quadrics {

// Owns an RTCDevice; Embree errors reported through rtcSetDeviceErrorFunction are recorded
// and rethrown as exceptions by check() (never thrown from inside Embree's C callbacks).
class Device;

// A model as one RTC_GEOMETRY_TYPE_USER geometry, one primitive per non-empty leaf cell, in
// the model's input coordinates. Owns its cell array; must outlive every scene it is attached
// to (until those scenes are released or the geometry detached).
class QuadricGeometry;

}  // namespace embree_quadrics
