#pragma once
// The camera interface every camera of a bench implements: real drivers (OpenCV VideoCapture,
// Aravis/GenICam, image sequences) and the simulated bench's cameras.
#include <optional>
#include <opencv2/core.hpp>
#include <string>

#include "core/camera.h"
#include "hw/frame.h"

namespace loupe::hw {

enum class PixelFormat { kMono8, kMono16, kBgr8 };

const char* to_string(PixelFormat format);

class CameraDevice {
 public:
  virtual ~CameraDevice() = default;

  virtual std::string name() const = 0;
  // Blocks until the next frame (simulated cameras render one). Throws loupe::Error naming the
  // camera when it cannot deliver one (vanished device, timeout): never hangs.
  virtual Frame grab() = 0;

  virtual PixelFormat pixel_format() const = 0;
  virtual cv::Size sensor_size() const = 0;

  // Settings; a device that cannot apply one throws loupe::Error saying why.
  virtual void set_exposure_us(double exposure_us) = 0;
  virtual double exposure_us() const = 0;
  virtual void set_gain_db(double gain_db) = 0;
  virtual double gain_db() const = 0;
  // Region of interest in sensor pixels; an empty rect means the full sensor.
  virtual void set_roi(const cv::Rect& roi) = 0;
  virtual cv::Rect roi() const = 0;
  virtual void set_frame_rate_hz(double hz) = 0;
  virtual double frame_rate_hz() const = 0;

  // The nominal (uncalibrated) model of the camera, when the configuration gives one.
  virtual std::optional<Camera> nominal_intrinsics() const { return std::nullopt; }
};

}  // namespace loupe::hw
