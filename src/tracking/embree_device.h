#pragma once
// One Embree 3 device whose errors become loupe::Error. Internal to loupe_tracking (which links
// Embree privately): only .cc files include this header, so the public headers stay free of Embree.
//
// Embree reports errors through a C callback (rtcSetDeviceErrorFunction) from inside its own code,
// where an exception must not be thrown; the callback records the first message and check() throws
// it after the call that caused it.
#include <embree3/rtcore.h>

#include <mutex>
#include <string>

namespace loupe::tracking {

class EmbreeDevice {
 public:
  // `config` is Embree's device configuration string ("" = defaults, e.g. "threads=1").
  // Throws loupe::Error if the device cannot be created (unsupported CPU, bad config).
  explicit EmbreeDevice(const std::string& config = "");
  ~EmbreeDevice();
  EmbreeDevice(const EmbreeDevice&) = delete;
  EmbreeDevice& operator=(const EmbreeDevice&) = delete;

  RTCDevice get() const { return device_; }

  // Throws loupe::Error("Embree: <context>: <code>: <message>") if Embree reported an error since
  // the last check, and clears it. Thread-safe.
  void check(const std::string& context) const;
  // Whether an error is pending (without clearing it).
  bool has_error() const;

 private:
  static void on_error(void* user, RTCError code, const char* message);

  RTCDevice device_ = nullptr;
  mutable std::mutex mutex_;
  mutable std::string pending_;  // the first error since the last check ("" = none)
};

// "RTC_ERROR_INVALID_ARGUMENT", ...
const char* embree_error_name(RTCError code);

}  // namespace loupe::tracking
