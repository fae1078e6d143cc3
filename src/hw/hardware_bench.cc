#include "hw/hardware_bench.h"

#include <chrono>
#include <cstdio>
#include <thread>

#include "core/error.h"
#include "hw/aravis_camera.h"
#include "hw/image_sequence_camera.h"
#include "hw/opencv_camera.h"
#include "hw/shot_axis.h"
#include "hw/shot_controller.h"
#include "hw/simulated_bench.h"
#include "hw/watched_devices.h"

namespace loupe::hw {
namespace {

std::unique_ptr<CameraDevice> open_camera(const HardwareCameraConfig& c) {
  if (c.driver == "aravis") {
    AravisCameraOptions o;
    o.device_id = c.device;
    if (c.pixel_format == "Mono16") {
      o.pixel_format = PixelFormat::kMono16;
    } else if (c.pixel_format != "Mono8") {
      throw Error("camera '" + c.name + "': pixel_format must be Mono8 or Mono16");
    }
    o.timeout_s = c.timeout_s;
    return std::make_unique<AravisCamera>(o);
  }
  if (c.driver == "opencv") {
    OpenCvCameraOptions o;
    o.source = c.device;
    o.to_mono = true;
    return std::make_unique<OpenCvCamera>(o);
  }
  return std::make_unique<ImageSequenceCamera>(c.device);
}

}  // namespace

HardwareBench::HardwareBench(const BenchConfig& config)
    : name_(config.name), stages_(stage_groups(config)) {
  const HardwareConfig& hw = *config.hardware;
  watchdog_ = std::make_unique<DeviceWatchdog>([this](const std::string& device, double seconds) {
    const auto busy = busy_with_.find(device);
    char took[32];
    std::snprintf(took, sizeof took, "%.1f", seconds);
    motion_.stop_around_hung_call(device + " gave no answer within " + took + " s (the call is still in progress)",
                                  busy == busy_with_.end() ? std::vector<std::string>{} : busy->second);
  });
  std::map<std::string, std::vector<std::string>> axes_of_port;
  for (const auto& a : hw.axes) axes_of_port[a.port].push_back(a.name);
  for (const StageConfig& stage : config.stages) {
    for (const AxisConfig& axis : stage.axes) {
      const HardwareAxisConfig* device = nullptr;
      for (const auto& a : hw.axes) {
        if (a.name == axis.drive.name) device = &a;
      }
      if (device == nullptr) {
        throw Error(config.file.string() + ": axis '" + axis.drive.name +
                    "' has no device in hardware.axes");
      }
      auto& controller = controllers_[device->port];
      if (!controller) {
        ShotControllerOptions o;
        o.serial.baud = device->baud;
        o.serial.rtscts = device->rtscts;
        o.reply_timeout = std::chrono::milliseconds(device->timeout_ms);
        controller = std::make_shared<ShotController>(device->port, o);
      }
      const ShotAxisConfig shot =
          axis.drive.kind == AxisKind::kTranslation
              ? ShotAxisConfig::translation(axis.drive.name, device->channel, device->pulses_per_unit_cfg)
              : ShotAxisConfig::rotation(axis.drive.name, device->channel, device->pulses_per_unit_cfg);
      // A move is two exchanges, each a write and a reply within the timeout.
      const std::chrono::milliseconds limit(4 * device->timeout_ms + 1000);
      auto watched = std::make_shared<WatchedAxis>(std::make_shared<ShotAxis>(controller, shot), *watchdog_, limit);
      busy_with_[watched->device()] = axes_of_port[device->port];
      motion_.add_axis(watched, axis.limits);
    }
  }
  for (const HardwareCameraConfig& c : hw.cameras) {
    try {
      const std::chrono::milliseconds limit(static_cast<long long>(1000 * c.timeout_s) + 2000);
      cameras_[c.name] = std::make_unique<WatchedCamera>(open_camera(c), c.name, *watchdog_, limit);
    } catch (const Error& e) {
      throw Error("camera '" + c.name + "' (" + c.driver + " " + c.device + "): " + e.what());
    }
    camera_order_.push_back(c.name);
  }
}

HardwareBench::~HardwareBench() = default;

CameraDevice& HardwareBench::camera(const std::string& name) {
  auto it = cameras_.find(name);
  if (it == cameras_.end()) no_such_camera(name);
  return *it->second;
}

void HardwareBench::wait(double seconds) {
  using clock = std::chrono::steady_clock;
  const auto end = clock::now() + std::chrono::duration<double>(seconds);
  do {
    motion_.poll();
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  } while (clock::now() < end);
}

double HardwareBench::settle(double timeout_s) {
  using clock = std::chrono::steady_clock;
  const auto start = clock::now();
  while (motion_.any_moving()) {
    motion_.poll();
    const double elapsed = std::chrono::duration<double>(clock::now() - start).count();
    if (elapsed > timeout_s) {
      motion_.emergency_stop("axes still moving after " + std::to_string(timeout_s) + " s");
      throw Error("bench '" + name_ + "': axes did not settle within " + std::to_string(timeout_s) + " s");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return std::chrono::duration<double>(clock::now() - start).count();
}

}  // namespace loupe::hw
