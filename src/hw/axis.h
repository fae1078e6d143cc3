#pragma once
// One motion axis (a translation in mm or a rotation in rad). Commands are non-blocking: the
// axis moves while the caller steps its clock (simulated) or polls (real). Every command of loupe
// reaches an axis through the motion layer (motion_layer.h), never directly.
#include <string>

#include "core/error.h"

namespace loupe::hw {

enum class AxisKind { kTranslation /* mm */, kRotation /* rad */ };

struct AxisStatus {
  double position = 0.0;   // encoder / controller position (mm or rad)
  double target = 0.0;     // last commanded absolute position
  bool moving = false;
  bool at_limit = false;   // a hardware limit switch is active
  bool fault = false;      // the device reports an error (see fault_reason)
  std::string fault_reason;
};

class Axis {
 public:
  virtual ~Axis() = default;
  virtual std::string name() const = 0;
  virtual AxisKind kind() const = 0;
  // Starts a move to an absolute position. Throws loupe::Error naming the axis when the device
  // refuses (NG reply, no reply).
  virtual void move_to(double position) = 0;
  virtual void stop() = 0;            // decelerating stop
  virtual void emergency_stop() = 0;  // immediate stop
  virtual AxisStatus status() const = 0;
  // Travel speed (mm/s or rad/s) for the next moves; axes with a fixed speed refuse.
  virtual void set_speed(double speed) {
    (void)speed;
    throw Error("axis '" + name() + "': speed is not adjustable");
  }
  virtual double speed() const { return 0.0; }
};

}  // namespace loupe::hw
