#pragma once
// The PI controller of paper 000's servo loops (§IV.B, Fig. 11), in the positional form the
// paper's gains imply: the stage is commanded to start - u_k with
//   u_k = Kp e_k + Ki sum_{j<=k} e_j,
// e_k being the error measured at cycle k (already through inv(J1) or pinv(J3), so in rad or mm
// of stage motion). With the paper's Kp1 = 0.18, Ki1 = 0.55 a unit step error goes 1, 0.27, 0.25,
// 0.12, 0.08, ... (7-9 cycles to 0.1 deg from a degree, as its Table II); the same gains in the
// incremental form (a move of u_k at each cycle) would oscillate. Kp = 0, Ki = 1 is the deadbeat
// controller of an integrating plant whose Jacobian is exact: one cycle per error, then what the
// calibration, backlash and quantisation leave.
#include <Eigen/Core>
#include <string>

namespace loupe::assembly {

struct PiGains {
  double kp = 0.0;
  double ki = 0.0;
  // Throws loupe::Error naming `what` when a gain is negative, not finite, or both are 0.
  void check(const std::string& what) const;
};

class PiController {
 public:
  // `dims` errors (>= 1). Throws loupe::Error for bad gains or dims.
  PiController(int dims, PiGains gains, std::string what = "PI controller");

  // Feeds one error and returns u_k (same size). Throws loupe::Error for a wrong size or a
  // non-finite error.
  Eigen::VectorXd update(const Eigen::VectorXd& error);
  // The output the last update() returned (zero before the first).
  const Eigen::VectorXd& output() const { return output_; }
  const Eigen::VectorXd& integral() const { return integral_; }
  int updates() const { return updates_; }
  const PiGains& gains() const { return gains_; }
  void reset();

 private:
  PiGains gains_;
  std::string what_;
  Eigen::VectorXd integral_, output_;
  int updates_ = 0;
};

}  // namespace loupe::assembly
