#pragma once
// A simulated stepper-driven stage axis as paper 000 models its drives: a position loop whose
// velocity follows the command through a first-order lag, integrated to position, quantised to
// the drive's resolution (1 um; 0.001 deg about X/Y; 0.02 deg about Z), with backlash between the
// motor and the load, a speed limit and travel limits (limit switches).
//
// What leaves it (status()) is what a real controller reports: the commanded target and the
// motor-side step count. The load's true position, with its scale error and backlash, is only
// available through true_position() (the truth API, for tests and reports).
#include <memory>
#include <random>
#include <string>

#include "hw/axis.h"
#include "hw/simulated_faults.h"

namespace loupe::hw {

struct StepperAxisOptions {
  std::string name;
  AxisKind kind = AxisKind::kTranslation;
  double resolution = 0.001;      // one step: mm or rad
  double max_speed = 1.0;         // mm/s or rad/s
  double lag_time_s = 0.02;       // first-order lag of the velocity loop
  double position_gain = 40.0;    // 1/s: velocity command = gain * remaining distance
  double backlash = 0.0;          // dead band between motor and load (mm or rad)
  double scale_error = 0.0;       // true travel = (1 + scale_error) * load travel
  double min_position = -1e9;     // limit switches (mm or rad)
  double max_position = 1e9;
  double initial_position = 0.0;
  // Fault injection (hw/simulated_faults.h): while it says stalled, the motor does not move but
  // the drive keeps reporting the move. Null: no fault can be injected.
  std::shared_ptr<const AxisFaultHook> fault;

  // Throws loupe::Error naming the axis and the bad option.
  void check() const;
};

class StepperAxis : public Axis {
 public:
  explicit StepperAxis(const StepperAxisOptions& options);

  std::string name() const override { return options_.name; }
  AxisKind kind() const override { return options_.kind; }
  void move_to(double position) override;
  void stop() override;
  void emergency_stop() override;
  AxisStatus status() const override;
  void set_speed(double speed) override;
  double speed() const override { return speed_; }

  // Advances the drive by dt_s of simulated time (internally in small sub-steps).
  void advance(double dt_s);

  // Truth API: where the load really is (backlash and scale error included).
  double true_position() const;
  // The motor position before quantisation (for tests of the dynamics).
  double motor_position() const { return motor_; }
  const StepperAxisOptions& options() const { return options_; }

 private:
  void step(double dt_s);
  long long steps_of(double position) const;

  StepperAxisOptions options_;
  double speed_;
  double target_;    // quantised commanded position
  double motor_;     // continuous motor position
  double velocity_ = 0.0;
  double load_;      // load position on the motor's scale (backlash dead band applied)
  bool at_limit_ = false;
};

}  // namespace loupe::hw
