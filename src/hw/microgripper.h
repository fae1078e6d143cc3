#pragma once
// The microgripper of paper 002 as an axis whose position is the jaws' opening (mm), driven
// through the motion layer like every other axis.
#include <string>

#include "hw/motion_layer.h"

namespace loupe::hw {

class Microgripper {
 public:
  // `axis` names the jaws axis in `motion`; open_mm is the opening open() goes to (within the
  // axis's soft limits, checked here).
  Microgripper(MotionLayer& motion, std::string axis, double open_mm);

  void open();
  void close();  // to the axis's soft minimum (closed on nothing: 0)
  void set_opening(double opening_mm);
  double opening_mm() const;  // encoder
  bool moving() const;

 private:
  MotionLayer& motion_;
  std::string axis_;
  double open_mm_;
};

}  // namespace loupe::hw
