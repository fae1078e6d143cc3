#pragma once
// A stage axis and a camera with every call under a DeviceWatchdog (hw/device_watchdog.h): what
// the hardware bench hands the motion layer and the procedures. Each call is watched for the
// limit given (its driver's timeout with a margin) and named as the device ("stage axis 'mx'",
// "camera 'C1'"); otherwise they are the devices they wrap.
#include <chrono>
#include <memory>

#include "hw/axis.h"
#include "hw/camera_device.h"
#include "hw/device_watchdog.h"

namespace loupe::hw {

class WatchedAxis : public Axis {
 public:
  WatchedAxis(std::shared_ptr<Axis> axis, DeviceWatchdog& watchdog, std::chrono::milliseconds limit);

  std::string name() const override { return axis_->name(); }
  AxisKind kind() const override { return axis_->kind(); }
  void move_to(double position) override;
  void stop() override;
  void emergency_stop() override;
  AxisStatus status() const override;
  void set_speed(double speed) override;
  double speed() const override { return axis_->speed(); }

  // "stage axis 'mx'": how the watchdog names it.
  std::string device() const { return "stage axis '" + axis_->name() + "'"; }

 private:
  DeviceWatchdog::Watch watch() const { return watchdog_.watch(device(), limit_); }
  std::shared_ptr<Axis> axis_;
  DeviceWatchdog& watchdog_;
  std::chrono::milliseconds limit_;
};

class WatchedCamera : public CameraDevice {
 public:
  // `name`: the bench's name for the camera (the driver's own name may be the device id).
  WatchedCamera(std::unique_ptr<CameraDevice> camera, std::string name, DeviceWatchdog& watchdog,
                std::chrono::milliseconds limit);

  std::string name() const override { return camera_->name(); }
  Frame grab() override;
  PixelFormat pixel_format() const override { return camera_->pixel_format(); }
  cv::Size sensor_size() const override { return camera_->sensor_size(); }
  void set_exposure_us(double exposure_us) override;
  double exposure_us() const override { return camera_->exposure_us(); }
  void set_gain_db(double gain_db) override;
  double gain_db() const override { return camera_->gain_db(); }
  void set_roi(const cv::Rect& roi) override;
  cv::Rect roi() const override { return camera_->roi(); }
  void set_frame_rate_hz(double hz) override;
  double frame_rate_hz() const override { return camera_->frame_rate_hz(); }
  std::optional<Camera> nominal_intrinsics() const override { return camera_->nominal_intrinsics(); }

  std::string device() const { return "camera '" + name_ + "'"; }

 private:
  DeviceWatchdog::Watch watch() const { return watchdog_.watch(device(), limit_); }
  std::unique_ptr<CameraDevice> camera_;
  std::string name_;
  DeviceWatchdog& watchdog_;
  std::chrono::milliseconds limit_;
};

}  // namespace loupe::hw
