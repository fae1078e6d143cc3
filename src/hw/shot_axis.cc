#include "hw/shot_axis.h"

#include <cmath>

#include "core/error.h"
#include "core/units.h"

namespace loupe::hw {

ShotAxisConfig ShotAxisConfig::translation(std::string name, int channel, double pulses_per_um) {
  // pulses/mm = pulses/um * um/mm
  return {std::move(name), channel, AxisKind::kTranslation, pulses_per_um * mm_to_um(1.0)};
}

ShotAxisConfig ShotAxisConfig::rotation(std::string name, int channel, double pulses_per_deg) {
  // pulses/rad = pulses/deg * deg/rad
  return {std::move(name), channel, AxisKind::kRotation, pulses_per_deg * rad_to_deg(1.0)};
}

void ShotAxisConfig::check() const {
  const std::string who = "SHOT axis '" + name + "'";
  if (name.empty()) throw Error("SHOT axis: the name is empty");
  if (channel != 1 && channel != 2) {
    throw Error(who + ": channel " + std::to_string(channel) + " does not exist (the controller has 1 and 2)");
  }
  if (!std::isfinite(pulses_per_unit) || pulses_per_unit <= 0) {
    throw Error(who + ": pulses per " + (kind == AxisKind::kTranslation ? "mm" : "rad") + " must be positive, not " +
                std::to_string(pulses_per_unit));
  }
}

ShotAxis::ShotAxis(std::shared_ptr<ShotController> controller, ShotAxisConfig config)
    : controller_(std::move(controller)), config_(std::move(config)) {
  LOUPE_CHECK(controller_ != nullptr, "a SHOT axis needs a controller");
  config_.check();
}

std::int64_t ShotAxis::to_pulses(double position) const {
  const double pulses = std::round(position * config_.pulses_per_unit);
  if (!std::isfinite(pulses) || std::abs(pulses) > static_cast<double>(shot::kMaxPulses)) {
    throw Error("SHOT axis '" + config_.name + "': position " + std::to_string(position) + " is " +
                std::to_string(pulses) + " pulses, beyond the controller's range");
  }
  return static_cast<std::int64_t>(pulses);
}

double ShotAxis::from_pulses(std::int64_t pulses) const { return static_cast<double>(pulses) / config_.pulses_per_unit; }

void ShotAxis::move_to(double position) {
  const std::int64_t pulses = to_pulses(position);
  try {
    controller_->move_absolute(config_.channel, pulses);
  } catch (const Error& e) {
    throw with_context("SHOT axis '" + config_.name + "'", e);
  }
  target_ = position;
}

void ShotAxis::stop() {
  try {
    controller_->stop(shot::channel_of_axis(config_.channel));
    target_.reset();
  } catch (const Error& e) {
    throw with_context("SHOT axis '" + config_.name + "'", e);
  }
}

void ShotAxis::emergency_stop() {
  try {
    controller_->emergency_stop();
    target_.reset();
  } catch (const Error& e) {
    throw with_context("SHOT axis '" + config_.name + "'", e);
  }
}

AxisStatus ShotAxis::status() const {
  shot::Status s;
  try {
    s = controller_->status();
  } catch (const Error& e) {
    throw with_context("SHOT axis '" + config_.name + "'", e);
  }
  AxisStatus out;
  out.position = from_pulses(s.positions_pulses[config_.channel - 1]);
  out.target = target_.value_or(out.position);
  out.moving = s.busy;
  out.at_limit = s.at_limit(config_.channel);
  out.fault = !s.ack1_ok;
  if (out.fault) out.fault_reason = "the controller reports a command or parameter error (ACK1 X)";
  return out;
}

}  // namespace loupe::hw
