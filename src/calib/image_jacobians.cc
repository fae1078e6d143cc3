#include "calib/image_jacobians.h"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <cmath>
#include <limits>
#include <sstream>

#include "core/error.h"
#include "core/units.h"

namespace loupe::calib {

void JacobianEstimateOptions::check() const {
  if (!(max_condition_number > 1.0)) {
    throw Error("jacobian options: max_condition_number must be > 1");
  }
  if (min_samples_per_input < 1) {
    throw Error("jacobian options: min_samples_per_input must be >= 1");
  }
}

double condition_number(const Eigen::MatrixXd& m) {
  if (m.size() == 0) return std::numeric_limits<double>::infinity();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(m);
  const Eigen::VectorXd& s = svd.singularValues();
  const double smin = s(s.size() - 1);
  if (smin <= 0.0 || (m.rows() < m.cols())) return std::numeric_limits<double>::infinity();
  return s(0) / smin;
}

double wrap_line_angle(double angle_rad) {
  double a = std::fmod(angle_rad + kPi / 2, kPi);
  if (a < 0) a += kPi;
  return a - kPi / 2;
}

JacobianEstimate estimate_image_jacobian(const std::vector<JacobianSample>& samples,
                                         const JacobianEstimateOptions& options,
                                         const std::string& what) {
  options.check();
  if (samples.empty()) throw Error(what + ": no samples");
  const Eigen::Index n = samples[0].increment.size();
  const Eigen::Index m = samples[0].feature_change.size();
  if (n == 0 || m == 0) throw Error(what + ": sample 0 has an empty increment or feature change");
  int fitted = 0;
  for (size_t k = 0; k < samples.size(); ++k) {
    const JacobianSample& s = samples[k];
    if (s.increment.size() != n || s.feature_change.size() != m) {
      std::ostringstream msg;
      msg << what << ": sample " << k << " has " << s.increment.size() << " inputs and "
          << s.feature_change.size() << " features; sample 0 has " << n << " and " << m;
      throw Error(msg.str());
    }
    if (!s.increment.allFinite() || !s.feature_change.allFinite()) {
      throw Error(what + ": sample " + std::to_string(k) + " is not finite");
    }
    if (!s.after_reversal || options.fit_reversal_samples) ++fitted;
  }
  const int needed = std::max<int>(static_cast<int>(n), options.min_samples_per_input * static_cast<int>(n));
  if (fitted < needed) {
    std::ostringstream msg;
    msg << what << ": " << fitted << " usable samples (of " << samples.size()
        << "), at least " << needed << " needed for " << n << " inputs";
    throw Error(msg.str());
  }

  Eigen::MatrixXd x(fitted, n);
  Eigen::MatrixXd y(fitted, m);
  std::vector<bool> used(samples.size(), false);
  int row = 0;
  for (size_t k = 0; k < samples.size(); ++k) {
    if (samples[k].after_reversal && !options.fit_reversal_samples) continue;
    x.row(row) = samples[k].increment.transpose();
    y.row(row) = samples[k].feature_change.transpose();
    used[k] = true;
    ++row;
  }
  for (Eigen::Index j = 0; j < n; ++j) {
    if (x.col(j).norm() == 0.0) {
      throw Error(what + ": input " + std::to_string(j) + " is never moved in the fitted samples");
    }
  }
  // Columns are scaled to unit norm before judging the conditioning, so that mixing units (or
  // step sizes) does not count as degeneracy; only linear dependence does.
  Eigen::VectorXd col_norm = x.colwise().norm().transpose();
  const Eigen::MatrixXd x_scaled = x * col_norm.cwiseInverse().asDiagonal();
  const double cond = condition_number(x_scaled);
  if (!(cond <= options.max_condition_number)) {
    std::ostringstream msg;
    msg << what << ": the increments are degenerate (condition number " << cond
        << " > " << options.max_condition_number << "): the inputs are not moved independently";
    throw Error(msg.str());
  }

  JacobianEstimate est;
  // x J^T = y in the least-squares sense.
  const Eigen::MatrixXd jt = x_scaled.jacobiSvd(Eigen::ComputeThinU | Eigen::ComputeThinV).solve(y);
  est.jacobian = (col_norm.cwiseInverse().asDiagonal() * jt).transpose();
  est.condition_number = cond;
  est.samples_fitted = fitted;
  est.fitted = used;
  est.residuals.reserve(samples.size());
  Eigen::VectorXd sum_sq = Eigen::VectorXd::Zero(m);
  for (size_t k = 0; k < samples.size(); ++k) {
    Eigen::VectorXd r = samples[k].feature_change - est.jacobian * samples[k].increment;
    if (used[k]) sum_sq += r.cwiseAbs2();
    est.residuals.push_back(std::move(r));
  }
  est.rms_residual_per_feature = (sum_sq / fitted).cwiseSqrt();
  est.rms_residual = std::sqrt(sum_sq.sum() / (static_cast<double>(fitted) * m));
  return est;
}

Eigen::VectorXd solve_increment(const Eigen::MatrixXd& jacobian, const Eigen::VectorXd& feature_change,
                                const std::string& what, double max_condition) {
  if (jacobian.rows() != feature_change.size()) {
    throw Error(what + ": " + std::to_string(jacobian.rows()) + " rows but " +
                std::to_string(feature_change.size()) + " feature changes");
  }
  if (jacobian.cols() > jacobian.rows() || jacobian.cols() == 0) {
    throw Error(what + ": " + std::to_string(jacobian.rows()) + "x" + std::to_string(jacobian.cols()) +
                " cannot be inverted (fewer features than inputs)");
  }
  if (!jacobian.allFinite() || !feature_change.allFinite()) throw Error(what + ": not finite");
  const double cond = condition_number(jacobian);
  if (!(cond <= max_condition)) {
    throw Error(what + ": rank-deficient (condition number " + std::to_string(cond) + ")");
  }
  if (jacobian.rows() == jacobian.cols()) return jacobian.partialPivLu().solve(feature_change);
  return jacobian.jacobiSvd(Eigen::ComputeThinU | Eigen::ComputeThinV).solve(feature_change);
}

}  // namespace loupe::calib
