#include "calib/virtual_one_shot_calibration.h"

#include <cmath>

#include "calib/virtual_linear_init.h"
#include "core/error.h"

namespace loupe::calib {

VirtualCalibrationResult calibrate_virtual_camera_one_shot(const LinePairSet& pairs,
                                                           const PinholeIntrinsics& intrinsics,
                                                           const std::optional<VirtualPsi>& start,
                                                           const VirtualCalibrationOptions& options) {
  options.check();
  validate_line_pairs(pairs, "virtual calibration (one-shot)", options.limits);
  const LinePairSet ideal = undistort_line_pairs(pairs, intrinsics);
  VirtualCalibrationResult result;
  result.initialisation = start ? "given" : "linear";
  result.initial_psi = start ? *start : linear_initialisation(ideal.pairs, intrinsics);
  const double u0 = intrinsics.cx, v0 = intrinsics.cy, sigma = options.endpoint_sigma_px;
  const std::vector<int> active = all_psi_parameters(options);
  const VirtualPsi base = result.initial_psi;
  const ResidualFunction f = [&ideal, u0, v0, base, &active, sigma](const Eigen::VectorXd& x, Eigen::VectorXd* r,
                                                                    Eigen::MatrixXd* j) {
    Eigen::Matrix<double, kPsiSize, 1> v = base.vector();
    for (std::size_t i = 0; i < active.size(); ++i) v[active[i]] = x[static_cast<Eigen::Index>(i)];
    weighted_residuals(VirtualPsi::from_vector(v), u0, v0, ideal.pairs, sigma, active, r, j);
  };
  Eigen::VectorXd x(static_cast<Eigen::Index>(active.size()));
  const Eigen::Matrix<double, kPsiSize, 1> v0vec = base.vector();
  for (std::size_t i = 0; i < active.size(); ++i) x[static_cast<Eigen::Index>(i)] = v0vec[active[i]];
  Eigen::VectorXd r0;
  f(x, &r0, nullptr);
  const SolverReport rep = levenberg_marquardt(f, x, options.solver);
  Eigen::Matrix<double, kPsiSize, 1> v = base.vector();
  for (std::size_t i = 0; i < active.size(); ++i) v[active[i]] = x[static_cast<Eigen::Index>(i)];
  result.psi = VirtualPsi::from_vector(v);
  result.u0 = u0;
  result.v0 = v0;
  Eigen::VectorXd r1;
  f(x, &r1, nullptr);
  VirtualCalibrationStage st;
  st.name = "one-shot";
  for (int i : active) st.parameters.push_back(psi_name(i));
  st.iterations = rep.iterations;
  const auto n = static_cast<double>(std::max<Eigen::Index>(r1.size(), 1));
  st.rms_before_px = sigma * std::sqrt(r0.squaredNorm() / n);
  st.rms_after_px = sigma * std::sqrt(r1.squaredNorm() / n);
  st.converged = rep.converged;
  st.stop_reason = rep.stop_reason;
  result.stages.push_back(st);
  finish_virtual_result(ideal, intrinsics, active, options, result);
  return result;
}

}  // namespace loupe::calib
