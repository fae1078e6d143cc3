#include "assembly/pi_controller.h"

#include <cmath>

#include "core/error.h"

namespace loupe::assembly {

void PiGains::check(const std::string& what) const {
  if (!std::isfinite(kp) || !std::isfinite(ki) || kp < 0 || ki < 0) {
    throw Error(what + ": gains must be finite and >= 0 (Kp " + std::to_string(kp) + ", Ki " + std::to_string(ki) + ")");
  }
  if (kp == 0 && ki == 0) throw Error(what + ": Kp and Ki are both 0: the loop would never move");
}

PiController::PiController(int dims, PiGains gains, std::string what) : gains_(gains), what_(std::move(what)) {
  if (dims < 1) throw Error(what_ + ": needs at least one error component");
  gains_.check(what_);
  integral_ = Eigen::VectorXd::Zero(dims);
  output_ = Eigen::VectorXd::Zero(dims);
}

Eigen::VectorXd PiController::update(const Eigen::VectorXd& error) {
  if (error.size() != integral_.size()) {
    throw Error(what_ + ": error has " + std::to_string(error.size()) + " components, expected " +
                std::to_string(integral_.size()));
  }
  if (!error.allFinite()) throw Error(what_ + ": the error is not finite");
  integral_ += error;
  output_ = gains_.kp * error + gains_.ki * integral_;
  ++updates_;
  return output_;
}

void PiController::reset() {
  integral_.setZero();
  output_.setZero();
  updates_ = 0;
}

}  // namespace loupe::assembly
