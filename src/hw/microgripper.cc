#include "hw/microgripper.h"

#include "core/error.h"

namespace loupe::hw {

Microgripper::Microgripper(MotionLayer& motion, std::string axis, double open_mm)
    : motion_(motion), axis_(std::move(axis)), open_mm_(open_mm) {
  const AxisLimits& limits = motion_.limits(axis_);
  if (motion_.kind(axis_) != AxisKind::kTranslation) {
    throw Error("microgripper: axis '" + axis_ + "' must be a translation (the opening in mm)");
  }
  if (open_mm < limits.soft_min || open_mm > limits.soft_max) {
    throw Error("microgripper: opening " + std::to_string(open_mm) + " mm is outside axis '" +
                axis_ + "''s soft limits");
  }
}

void Microgripper::open() { motion_.move_to(axis_, open_mm_); }
void Microgripper::close() { motion_.move_to(axis_, std::max(0.0, motion_.limits(axis_).soft_min)); }
void Microgripper::set_opening(double opening_mm) { motion_.move_to(axis_, opening_mm); }
double Microgripper::opening_mm() const { return motion_.status(axis_).position; }
bool Microgripper::moving() const { return motion_.status(axis_).moving; }

}  // namespace loupe::hw
