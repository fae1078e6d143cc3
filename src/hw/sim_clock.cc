#include "hw/sim_clock.h"

#include <cmath>
#include <string>

#include "core/error.h"

namespace loupe::hw {

void SimClock::advance(double dt_s) {
  if (!(dt_s >= 0.0) || !std::isfinite(dt_s)) {
    throw Error("simulated clock: cannot advance by " + std::to_string(dt_s) + " s");
  }
  now_s_ += dt_s;
}

}  // namespace loupe::hw
