#pragma once
// A bench of real devices, from a bench file's "hardware" section: SHOT stage controllers (one per
// serial port, shared by its axes) and Aravis / OpenCV / image-sequence cameras. Every axis goes
// through the motion layer with the limits of its stage in "stages". Every device call is watched
// (hw/device_watchdog.h): one that hangs past its driver's timeout stops the other stages and
// latches a fault naming the device.
#include <map>
#include <string>
#include <vector>
#include <memory>

#include "hw/bench.h"
#include "hw/bench_config.h"
#include "hw/device_watchdog.h"

namespace loupe::hw {

class ShotController;

class HardwareBench : public Bench {
 public:
  // Opens every device; throws loupe::Error naming the device that fails.
  explicit HardwareBench(const BenchConfig& config);
  ~HardwareBench() override;

  std::string name() const override { return name_; }
  bool simulated() const override { return false; }
  std::vector<std::string> camera_names() const override { return camera_order_; }
  CameraDevice& camera(const std::string& name) override;
  MotionLayer& motion() override { return motion_; }
  const std::vector<StageGroup>& stages() const override { return stages_; }
  // Sleeps on the wall clock, polling the axes (a fault latches in the motion layer).
  void wait(double seconds) override;
  double settle(double timeout_s = 60.0) override;
  const DeviceWatchdog& watchdog() const { return *watchdog_; }

 private:
  std::string name_;
  MotionLayer motion_;
  // What a hung call of each watched device keeps busy: the axes of its controller.
  std::map<std::string, std::vector<std::string>> busy_with_;
  std::unique_ptr<DeviceWatchdog> watchdog_;  // before the devices, which report to it
  std::map<std::string, std::shared_ptr<ShotController>> controllers_;  // by port
  std::map<std::string, std::unique_ptr<CameraDevice>> cameras_;
  std::vector<std::string> camera_order_;
  std::vector<StageGroup> stages_;
};

}  // namespace loupe::hw
