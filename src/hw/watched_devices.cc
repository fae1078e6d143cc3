#include "hw/watched_devices.h"

#include "core/error.h"

namespace loupe::hw {

WatchedAxis::WatchedAxis(std::shared_ptr<Axis> axis, DeviceWatchdog& watchdog, std::chrono::milliseconds limit)
    : axis_(std::move(axis)), watchdog_(watchdog), limit_(limit) {
  LOUPE_CHECK(axis_ != nullptr, "a watched axis needs an axis");
}

void WatchedAxis::move_to(double position) {
  const auto w = watch();
  axis_->move_to(position);
}

void WatchedAxis::stop() {
  const auto w = watch();
  axis_->stop();
}

void WatchedAxis::emergency_stop() {
  const auto w = watch();
  axis_->emergency_stop();
}

AxisStatus WatchedAxis::status() const {
  const auto w = watch();
  return axis_->status();
}

void WatchedAxis::set_speed(double speed) {
  const auto w = watch();
  axis_->set_speed(speed);
}

WatchedCamera::WatchedCamera(std::unique_ptr<CameraDevice> camera, std::string name, DeviceWatchdog& watchdog,
                             std::chrono::milliseconds limit)
    : camera_(std::move(camera)), name_(std::move(name)), watchdog_(watchdog), limit_(limit) {
  LOUPE_CHECK(camera_ != nullptr, "a watched camera needs a camera");
}

Frame WatchedCamera::grab() {
  const auto w = watch();
  return camera_->grab();
}

void WatchedCamera::set_exposure_us(double exposure_us) {
  const auto w = watch();
  camera_->set_exposure_us(exposure_us);
}

void WatchedCamera::set_gain_db(double gain_db) {
  const auto w = watch();
  camera_->set_gain_db(gain_db);
}

void WatchedCamera::set_roi(const cv::Rect& roi) {
  const auto w = watch();
  camera_->set_roi(roi);
}

void WatchedCamera::set_frame_rate_hz(double hz) {
  const auto w = watch();
  camera_->set_frame_rate_hz(hz);
}

}  // namespace loupe::hw
