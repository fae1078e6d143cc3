#pragma once
// Image Jacobians of paper 000 (§II.A, eqs 1-3; calibration as in its ref. [13]): linear maps from
// commanded stage increments to the image features they cause, estimated by least squares from
// samples of (commanded increment, measured feature change).
//   J1 (3x3): platform rotation (rad about X_w, Y_w, Z_w) -> line angles (rad) in C1, C2, C3.
//   J2 (2x3): manipulator translation (mm) -> feature point motion (px) in C1.
//   J3 (4x3): manipulator translation (mm) -> feature point motion (px) in C2 (rows 0-1), C3 (2-3).
// The estimator is generic (m features, n inputs) and pure: whatever commands the motions and
// measures the features is a procedure (assembly/jacobian_calibration_run.h). Units inside are mm
// and rad, so J2, J3 are px/mm (the paper prints px/um: divide by 1000).
#include <Eigen/Core>
#include <string>
#include <vector>

namespace loupe::calib {

struct JacobianSample {
  Eigen::VectorXd increment;       // commanded increment of the n inputs
  Eigen::VectorXd feature_change;  // measured change of the m features it caused
  // The first move after a direction reversal of some axis: part of it is lost to backlash. Such
  // samples are kept out of the fit unless Options::fit_reversal_samples, and their residuals
  // show the backlash.
  bool after_reversal = false;
};

struct JacobianEstimateOptions {
  // Degenerate sample sets (increments that do not span every input) are refused when the
  // condition number of the stacked increments exceeds this.
  double max_condition_number = 1e6;
  // Fewest fitted samples per input (the fit needs at least n; more give residual degrees of
  // freedom, which the residual rms needs to mean anything).
  int min_samples_per_input = 2;
  bool fit_reversal_samples = false;

  // Throws loupe::Error naming the bad option.
  void check() const;
};

struct JacobianEstimate {
  Eigen::MatrixXd jacobian;           // m x n
  double rms_residual = 0.0;          // over the fitted samples and all features
  Eigen::VectorXd rms_residual_per_feature;  // m, over the fitted samples
  // Per sample, in the order given (fitted or not): feature_change - J increment.
  std::vector<Eigen::VectorXd> residuals;
  std::vector<bool> fitted;           // whether the sample took part in the fit
  double condition_number = 0.0;      // of the stacked fitted increments (N x n)
  int samples_fitted = 0;
};

// Least squares J = argmin sum_k |y_k - J x_k|^2 over the fitted samples. `what` names the
// Jacobian in errors ("J1"). Throws loupe::Error for no samples, mismatched or non-finite sizes,
// too few samples, or a degenerate set (naming the input that is not excited).
JacobianEstimate estimate_image_jacobian(const std::vector<JacobianSample>& samples,
                                         const JacobianEstimateOptions& options = {},
                                         const std::string& what = "jacobian");

// The increment that best explains a feature change: inv(J) y for a square J (the §V.B check
// with inv(J1)), the least-squares pinv(J) y for a tall one (pinv(J3)). Throws loupe::Error when J
// has more columns than rows, mismatched sizes, or is rank-deficient (condition > max_condition).
Eigen::VectorXd solve_increment(const Eigen::MatrixXd& jacobian, const Eigen::VectorXd& feature_change,
                                const std::string& what = "jacobian", double max_condition = 1e8);

// The 2-norm condition number of a matrix (largest / smallest singular value; inf if singular).
double condition_number(const Eigen::MatrixXd& m);

// Wraps a line-angle difference into [-pi/2, pi/2): a line's angle holds modulo pi, so angle
// features are differenced with this.
double wrap_line_angle(double angle_rad);

}  // namespace loupe::calib
