#include <stdexcept>
#include <string>
#include <utility>

#include "embree_quadrics/embree_quadrics.hpp"
#include "util/error.hpp"

namespace embree_quadrics {
namespace {

const char* error_name(RTCError code) {
  switch (code) {
    case RTC_ERROR_NONE:
      return "RTC_ERROR_NONE";
    case RTC_ERROR_UNKNOWN:
      return "RTC_ERROR_UNKNOWN";
    case RTC_ERROR_INVALID_ARGUMENT:
      return "RTC_ERROR_INVALID_ARGUMENT";
    case RTC_ERROR_INVALID_OPERATION:
      return "RTC_ERROR_INVALID_OPERATION";
    case RTC_ERROR_OUT_OF_MEMORY:
      return "RTC_ERROR_OUT_OF_MEMORY";
    case RTC_ERROR_UNSUPPORTED_CPU:
      return "RTC_ERROR_UNSUPPORTED_CPU";
    case RTC_ERROR_CANCELLED:
      return "RTC_ERROR_CANCELLED";
  }
  return "RTC_ERROR_?";
}

}  // namespace

void Device::record_error(void* log, RTCError code, const char* message) {
  // Called by Embree from C code, possibly on a worker thread: must not throw. Recording can
  // only fail on allocation failure, which we swallow (the error code stays readable through
  // rtcGetDeviceError).
  try {
    auto* errors = static_cast<ErrorLog*>(log);
    std::lock_guard lock(errors->mutex);
    errors->messages.push_back(std::string("Embree error ") + error_name(code) + ": " +
                               (message ? message : "(no message)"));
  } catch (...) {
  }
}

Device::Device(const std::string& config) : errors_(std::make_unique<ErrorLog>()) {
  device_ = rtcNewDevice(config.empty() ? nullptr : config.c_str());
  if (!device_) {
    const RTCError code = rtcGetDeviceError(nullptr);
    quadrics::fail("embree_quadrics",
                   "cannot create Embree device (config \"" + config + "\"): " + error_name(code));
  }
  rtcSetDeviceErrorFunction(device_, &Device::record_error, errors_.get());
}

Device::~Device() {
  if (device_) rtcReleaseDevice(device_);
}

Device::Device(Device&& other) noexcept
    : errors_(std::move(other.errors_)), device_(std::exchange(other.device_, nullptr)) {}

Device& Device::operator=(Device&& other) noexcept {
  if (this != &other) {
    if (device_) rtcReleaseDevice(device_);
    errors_ = std::move(other.errors_);
    device_ = std::exchange(other.device_, nullptr);
  }
  return *this;
}

void Device::check() const {
  if (!device_) quadrics::fail("embree_quadrics", "Device::check on a moved-from device");
  const RTCError pending = rtcGetDeviceError(device_);
  std::string text;
  {
    std::lock_guard lock(errors_->mutex);
    for (const std::string& m : errors_->messages) text += (text.empty() ? "" : "; ") + m;
    errors_->messages.clear();
  }
  if (text.empty() && pending != RTC_ERROR_NONE)
    text = std::string("Embree error ") + error_name(pending);
  if (!text.empty()) quadrics::fail("embree_quadrics", "" + text);
}

Scene::Scene(RTCDevice device, RTCSceneFlags flags, RTCBuildQuality quality)
    : scene_(rtcNewScene(device)) {
  if (!scene_) quadrics::fail("embree_quadrics", "rtcNewScene failed");
  rtcSetSceneFlags(scene_, flags);
  rtcSetSceneBuildQuality(scene_, quality);
}

Scene::~Scene() {
  if (scene_) rtcReleaseScene(scene_);
}

Scene::Scene(Scene&& other) noexcept : scene_(std::exchange(other.scene_, nullptr)) {}

Scene& Scene::operator=(Scene&& other) noexcept {
  if (this != &other) {
    if (scene_) rtcReleaseScene(scene_);
    scene_ = std::exchange(other.scene_, nullptr);
  }
  return *this;
}

}  // namespace embree_quadrics
