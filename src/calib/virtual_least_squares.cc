#include "calib/virtual_least_squares.h"

#include <Eigen/QR>
#include <Eigen/SVD>
#include <cmath>

#include "core/error.h"

namespace loupe::calib {
namespace {

double cost_of(const Eigen::VectorXd& r) { return 0.5 * r.squaredNorm(); }

bool finite_cost(double c) { return std::isfinite(c); }

bool small_step(const Eigen::VectorXd& d, const Eigen::VectorXd& x, double tol) {
  for (Eigen::Index i = 0; i < d.size(); ++i) {
    if (std::abs(d[i]) > tol * (std::abs(x[i]) + tol)) return false;
  }
  return true;
}

// Column norms of J (1 where a column is zero), for scaling.
Eigen::VectorXd column_scale(const Eigen::MatrixXd& j) {
  Eigen::VectorXd s(j.cols());
  for (Eigen::Index c = 0; c < j.cols(); ++c) {
    const double n = j.col(c).norm();
    s[c] = n > 0.0 ? n : 1.0;
  }
  return s;
}

}  // namespace

void SolverOptions::check() const {
  if (max_iterations <= 0) throw Error("solver options: max_iterations must be positive");
  if (!(step_tolerance > 0.0)) throw Error("solver options: step_tolerance must be positive");
  if (!(cost_tolerance >= 0.0)) throw Error("solver options: cost_tolerance must be >= 0");
  if (max_step_halvings < 0) throw Error("solver options: max_step_halvings must be >= 0");
  if (!(initial_lambda > 0.0)) throw Error("solver options: initial_lambda must be positive");
}

SolverReport gauss_newton(const ResidualFunction& f, Eigen::VectorXd& x, const SolverOptions& options) {
  options.check();
  SolverReport rep;
  Eigen::VectorXd r;
  Eigen::MatrixXd j;
  f(x, &r, &j);
  ++rep.evaluations;
  double cost = cost_of(r);
  rep.initial_cost = cost;
  if (!finite_cost(cost)) {
    rep.final_cost = cost;
    rep.stop_reason = "non-finite residuals at the start";
    return rep;
  }
  for (int it = 0; it < options.max_iterations; ++it) {
    const Eigen::VectorXd scale = column_scale(j);
    const Eigen::MatrixXd js = j * scale.cwiseInverse().asDiagonal();
    const Eigen::VectorXd d = scale.cwiseInverse().cwiseProduct(js.colPivHouseholderQr().solve(-r));
    if (!d.allFinite()) {
      rep.stop_reason = "singular normal equations";
      break;
    }
    double t = 1.0;
    Eigen::VectorXd x_new, r_new;
    double cost_new = cost;
    bool accepted = false;
    for (int h = 0; h <= options.max_step_halvings; ++h, t *= 0.5) {
      x_new = x + t * d;
      f(x_new, &r_new, nullptr);
      ++rep.evaluations;
      cost_new = cost_of(r_new);
      if (finite_cost(cost_new) && cost_new <= cost) {
        accepted = true;
        break;
      }
    }
    if (!accepted) {
      rep.converged = small_step(d, x, std::sqrt(options.step_tolerance));
      rep.stop_reason = rep.converged ? "at a minimum (no step lowers the cost)" : "no descent along the Gauss-Newton step";
      break;
    }
    const double decrease = cost - cost_new;
    x = x_new;
    ++rep.iterations;
    f(x, &r, &j);
    ++rep.evaluations;
    cost = cost_of(r);
    if (small_step(t * d, x, options.step_tolerance)) {
      rep.converged = true;
      rep.stop_reason = "step below tolerance";
      break;
    }
    if (decrease <= options.cost_tolerance * std::max(cost, 1e-300)) {
      rep.converged = true;
      rep.stop_reason = "cost decrease below tolerance";
      break;
    }
  }
  if (rep.stop_reason.empty()) rep.stop_reason = "iteration limit";
  rep.final_cost = cost;
  return rep;
}

SolverReport levenberg_marquardt(const ResidualFunction& f, Eigen::VectorXd& x,
                                 const SolverOptions& options) {
  options.check();
  SolverReport rep;
  Eigen::VectorXd r;
  Eigen::MatrixXd j;
  f(x, &r, &j);
  ++rep.evaluations;
  double cost = cost_of(r);
  rep.initial_cost = cost;
  if (!finite_cost(cost)) {
    rep.final_cost = cost;
    rep.stop_reason = "non-finite residuals at the start";
    return rep;
  }
  double lambda = options.initial_lambda;
  int rejected_in_a_row = 0;
  for (int it = 0; it < options.max_iterations;) {
    const Eigen::MatrixXd jtj = j.transpose() * j;
    const Eigen::VectorXd g = j.transpose() * r;
    Eigen::MatrixXd a = jtj;
    for (Eigen::Index i = 0; i < a.rows(); ++i) a(i, i) += lambda * std::max(jtj(i, i), 1e-12);
    const Eigen::VectorXd d = a.ldlt().solve(-g);
    Eigen::VectorXd x_new = x + d, r_new;
    f(x_new, &r_new, nullptr);
    ++rep.evaluations;
    const double cost_new = cost_of(r_new);
    if (d.allFinite() && finite_cost(cost_new) && cost_new < cost) {
      const double decrease = cost - cost_new;
      x = x_new;
      ++it;
      ++rep.iterations;
      rejected_in_a_row = 0;
      lambda = std::max(lambda / 3.0, 1e-12);
      f(x, &r, &j);
      ++rep.evaluations;
      cost = cost_of(r);
      if (small_step(d, x, options.step_tolerance)) {
        rep.converged = true;
        rep.stop_reason = "step below tolerance";
        break;
      }
      if (decrease <= options.cost_tolerance * std::max(cost, 1e-300)) {
        rep.converged = true;
        rep.stop_reason = "cost decrease below tolerance";
        break;
      }
    } else {
      lambda *= 4.0;
      if (++rejected_in_a_row > 40 || lambda > 1e16) {
        rep.converged = small_step(d, x, std::sqrt(options.step_tolerance));
        rep.stop_reason = rep.converged ? "at a minimum (no step lowers the cost)" : "damping limit reached";
        break;
      }
    }
  }
  if (rep.stop_reason.empty()) rep.stop_reason = "iteration limit";
  rep.final_cost = cost;
  return rep;
}

Eigen::MatrixXd inverse_normal_matrix(const Eigen::MatrixXd& jacobian, int* rank) {
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(jacobian, Eigen::ComputeThinV);
  const Eigen::VectorXd& sv = svd.singularValues();
  const double cut = sv.size() > 0 ? sv[0] * 1e-12 : 0.0;
  Eigen::VectorXd inv2 = Eigen::VectorXd::Zero(sv.size());
  int kept = 0;
  for (Eigen::Index i = 0; i < sv.size(); ++i) {
    if (sv[i] > cut) {
      inv2[i] = 1.0 / (sv[i] * sv[i]);
      ++kept;
    }
  }
  if (rank != nullptr) *rank = kept;
  return svd.matrixV() * inv2.asDiagonal() * svd.matrixV().transpose();
}

}  // namespace loupe::calib
