#include "tracking/embree_device.h"

#include "core/error.h"

namespace loupe::tracking {

const char* embree_error_name(RTCError code) {
  switch (code) {
    case RTC_ERROR_NONE: return "RTC_ERROR_NONE";
    case RTC_ERROR_UNKNOWN: return "RTC_ERROR_UNKNOWN";
    case RTC_ERROR_INVALID_ARGUMENT: return "RTC_ERROR_INVALID_ARGUMENT";
    case RTC_ERROR_INVALID_OPERATION: return "RTC_ERROR_INVALID_OPERATION";
    case RTC_ERROR_OUT_OF_MEMORY: return "RTC_ERROR_OUT_OF_MEMORY";
    case RTC_ERROR_UNSUPPORTED_CPU: return "RTC_ERROR_UNSUPPORTED_CPU";
    case RTC_ERROR_CANCELLED: return "RTC_ERROR_CANCELLED";
  }
  return "RTC_ERROR (unknown code)";
}

EmbreeDevice::EmbreeDevice(const std::string& config) {
  device_ = rtcNewDevice(config.empty() ? nullptr : config.c_str());
  if (device_ == nullptr) {
    throw Error("Embree: cannot create a device (config '" + config +
                "'): " + embree_error_name(rtcGetDeviceError(nullptr)));
  }
  rtcSetDeviceErrorFunction(device_, &EmbreeDevice::on_error, this);
}

EmbreeDevice::~EmbreeDevice() {
  if (device_ != nullptr) rtcReleaseDevice(device_);
}

void EmbreeDevice::on_error(void* user, RTCError code, const char* message) {
  auto* self = static_cast<EmbreeDevice*>(user);
  std::lock_guard<std::mutex> lock(self->mutex_);
  if (self->pending_.empty()) {
    self->pending_ = std::string(embree_error_name(code)) + ": " + (message != nullptr ? message : "");
  }
}

bool EmbreeDevice::has_error() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return !pending_.empty();
}

void EmbreeDevice::check(const std::string& context) const {
  std::string message;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    message.swap(pending_);
  }
  if (!message.empty()) throw Error("Embree: " + context + ": " + message);
}

}  // namespace loupe::tracking
