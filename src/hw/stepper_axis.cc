#include "hw/stepper_axis.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace loupe::hw {

void StepperAxisOptions::check() const {
  const std::string who = "axis '" + name + "': ";
  if (name.empty()) throw Error("stepper axis: empty name");
  if (!(resolution > 0)) throw Error(who + "resolution must be positive");
  if (!(max_speed > 0)) throw Error(who + "max_speed must be positive");
  if (!(lag_time_s > 0)) throw Error(who + "lag_time_s must be positive");
  if (!(position_gain > 0)) throw Error(who + "position_gain must be positive");
  if (!(backlash >= 0)) throw Error(who + "backlash must be >= 0");
  if (!(std::abs(scale_error) < 0.5)) throw Error(who + "scale_error must be within +-0.5");
  if (!(max_position > min_position)) throw Error(who + "max_position must exceed min_position");
  if (initial_position < min_position || initial_position > max_position) {
    throw Error(who + "initial_position is outside the travel");
  }
}

StepperAxis::StepperAxis(const StepperAxisOptions& options)
    : options_(options), speed_(options.max_speed) {
  options_.check();
  target_ = motor_ = load_ = steps_of(options_.initial_position) * options_.resolution;
}

long long StepperAxis::steps_of(double position) const {
  return std::llround(position / options_.resolution);
}

void StepperAxis::move_to(double position) {
  if (!std::isfinite(position)) throw Error("axis '" + name() + "': target is not finite");
  // The drive moves in whole steps: the target is the nearest one.
  target_ = steps_of(position) * options_.resolution;
  at_limit_ = false;
}

void StepperAxis::stop() { target_ = steps_of(motor_) * options_.resolution; }

void StepperAxis::emergency_stop() {
  velocity_ = 0.0;
  motor_ = steps_of(motor_) * options_.resolution;
  target_ = motor_;
}

void StepperAxis::set_speed(double speed) {
  if (!(speed > 0) || speed > options_.max_speed) {
    throw Error("axis '" + name() + "': speed " + std::to_string(speed) + " outside (0, " +
                std::to_string(options_.max_speed) + "]");
  }
  speed_ = speed;
}

void StepperAxis::advance(double dt_s) {
  if (!(dt_s >= 0)) throw Error("axis '" + name() + "': negative time step");
  // Sub-steps well below the lag keep the explicit integration stable and accurate.
  const double h_max = options_.lag_time_s / 20.0;
  while (dt_s > 0) {
    const double h = std::min(dt_s, h_max);
    step(h);
    dt_s -= h;
  }
}

void StepperAxis::step(double h) {
  // An injected stall: the motor holds (the load with it) while the move stays pending, so the
  // status keeps saying "moving" with the encoder short of the target.
  if (options_.fault && options_.fault->stalled) {
    velocity_ = 0.0;  // jammed; stop() or a new target near the motor ends the pending move
    return;
  }
  const double remaining = target_ - motor_;
  const double v_cmd = std::clamp(options_.position_gain * remaining, -speed_, speed_);
  velocity_ += (v_cmd - velocity_) * (h / options_.lag_time_s);
  double next = motor_ + velocity_ * h;
  // The drive does not overshoot its target by more than a step: it settles on it.
  if ((remaining > 0 && next > target_) || (remaining < 0 && next < target_)) {
    next = target_;
    velocity_ = 0.0;
  }
  if (std::abs(target_ - next) < 0.5 * options_.resolution && std::abs(velocity_) < 1e-3 * speed_) {
    next = target_;
    velocity_ = 0.0;
  }
  // Limit switches stop the motor.
  if (next < options_.min_position || next > options_.max_position) {
    next = std::clamp(next, options_.min_position, options_.max_position);
    velocity_ = 0.0;
    target_ = next;
    at_limit_ = true;
  }
  motor_ = next;
  // Backlash: the load follows the motor only once the dead band is taken up.
  const double half = 0.5 * options_.backlash;
  if (motor_ - load_ > half) load_ = motor_ - half;
  if (load_ - motor_ > half) load_ = motor_ + half;
}

AxisStatus StepperAxis::status() const {
  AxisStatus s;
  s.position = steps_of(motor_) * options_.resolution;
  s.target = target_;
  s.moving = velocity_ != 0.0 || std::abs(target_ - motor_) >= 0.5 * options_.resolution;
  s.at_limit = at_limit_;
  return s;
}

double StepperAxis::true_position() const {
  return options_.initial_position +
         (1.0 + options_.scale_error) * (load_ - steps_of(options_.initial_position) * options_.resolution);
}

}  // namespace loupe::hw
