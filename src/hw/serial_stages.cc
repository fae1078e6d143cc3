#include "hw/serial_stages.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "hw/shot_axis.h"
#include "hw/shot_controller.h"

namespace loupe::hw {
namespace {

// One channel of a simulated controller moving a stepper drive: pulses are the drive's steps.
class StepperChannel : public ShotChannelDrive {
 public:
  StepperChannel(std::shared_ptr<StepperAxis> drive, std::recursive_mutex& mutex)
      : drive_(std::move(drive)), mutex_(mutex), step_(drive_->options().resolution) {}

  void move_to(std::int64_t pulses) override {
    std::lock_guard lock(mutex_);
    drive_->move_to(static_cast<double>(pulses) * step_);
  }
  void stop() override {
    std::lock_guard lock(mutex_);
    drive_->stop();
  }
  void emergency_stop() override {
    std::lock_guard lock(mutex_);
    drive_->emergency_stop();
  }
  std::int64_t position() const override {
    std::lock_guard lock(mutex_);
    return std::llround(drive_->status().position / step_);
  }
  bool moving() const override {
    std::lock_guard lock(mutex_);
    return drive_->status().moving;
  }
  bool at_limit() const override {
    std::lock_guard lock(mutex_);
    return drive_->status().at_limit;
  }

 private:
  std::shared_ptr<StepperAxis> drive_;
  std::recursive_mutex& mutex_;
  double step_;
};

}  // namespace

SerialStages::SerialStages(const std::vector<std::vector<std::shared_ptr<StepperAxis>>>& drives,
                           std::recursive_mutex& drives_mutex, const SerialStagesOptions& options) {
  ShotControllerOptions controller_options;
  controller_options.reply_timeout = options.reply_timeout;
  for (const auto& stage : drives) {
    for (std::size_t first = 0; first < stage.size(); first += 2) {
      ShotSimulatorOptions so;
      const std::size_t n = std::min<std::size_t>(2, stage.size() - first);
      for (std::size_t c = 0; c < n; ++c) {
        so.drives[c] = std::make_shared<StepperChannel>(stage[first + c], drives_mutex);
      }
      Link l;
      l.simulator = std::make_unique<ShotSimulator>(so);
      l.controller = std::make_shared<ShotController>(l.simulator->device_path(), controller_options);
      for (std::size_t c = 0; c < n; ++c) {
        const StepperAxis& drive = *stage[first + c];
        ShotAxisConfig config;
        config.name = drive.name();
        config.channel = static_cast<int>(c) + 1;
        config.kind = drive.kind();
        config.pulses_per_unit = 1.0 / drive.options().resolution;
        axes_[config.name] = std::make_shared<ShotAxis>(l.controller, config);
        link_of_[config.name] = links_.size();
        l.axes.push_back(config.name);
      }
      links_.push_back(std::move(l));
    }
  }
}

// The driver's ends close before the simulators' (each simulator's server thread joins).
SerialStages::~SerialStages() {
  axes_.clear();
  for (Link& l : links_) l.controller.reset();
}

const SerialStages::Link& SerialStages::link(const std::string& axis) const {
  auto it = link_of_.find(axis);
  if (it == link_of_.end()) throw Error("serial stages: no axis named '" + axis + "'");
  return links_[it->second];
}

std::shared_ptr<Axis> SerialStages::axis(const std::string& name) const {
  link(name);
  return axes_.at(name);
}

ShotSimulator& SerialStages::controller(const std::string& axis) { return *link(axis).simulator; }

std::string SerialStages::port(const std::string& axis) const { return link(axis).simulator->device_path(); }

std::map<std::string, std::vector<std::string>> SerialStages::ports() const {
  std::map<std::string, std::vector<std::string>> out;
  for (const Link& l : links_) out[l.simulator->device_path()] = l.axes;
  return out;
}

}  // namespace loupe::hw
