#pragma once
// The two small nonlinear least-squares solvers of the virtual calibration, on residuals that are
// already weighted (r = W^(1/2) H):
//   - gauss_newton: eq (12) of paper 002, Psi_{k+1} = Psi_k - (J^T W J)^-1 J^T W H(Psi_k), solved
//     as the linear least-squares problem W^(1/2) J d = -W^(1/2) H by column-pivoting QR with
//     column scaling (the same step, better conditioned than forming J^T W J). A step that does
//     not lower the cost is halved until it does (a safeguard; an undamped Gauss-Newton step
//     otherwise). This is the solver of the step-wise stages.
//   - levenberg_marquardt: (J^T J + lambda diag(J^T J)) d = -J^T r with Marquardt's adaptive
//     lambda: the one-shot baseline and the optional full refinement.
#include <Eigen/Core>
#include <functional>
#include <string>

namespace loupe::calib {

// Evaluates the weighted residuals at x (always) and their Jacobian (when jacobian != nullptr).
using ResidualFunction =
    std::function<void(const Eigen::VectorXd& x, Eigen::VectorXd* residuals, Eigen::MatrixXd* jacobian)>;

struct SolverOptions {
  int max_iterations = 100;
  double step_tolerance = 1e-10;   // stop when |d_i| <= tol (|x_i| + tol) for every i
  double cost_tolerance = 1e-12;   // stop when the relative cost decrease is below this
  int max_step_halvings = 30;      // Gauss-Newton only
  double initial_lambda = 1e-3;    // Levenberg-Marquardt only
  void check() const;              // throws loupe::Error for non-positive limits
};

struct SolverReport {
  int iterations = 0;     // accepted steps
  int evaluations = 0;    // residual evaluations
  double initial_cost = 0.0;  // 0.5 |r|^2
  double final_cost = 0.0;
  bool converged = false;  // a tolerance was met (else the iteration limit or a failure)
  std::string stop_reason;
};

SolverReport gauss_newton(const ResidualFunction& f, Eigen::VectorXd& x, const SolverOptions& options);
SolverReport levenberg_marquardt(const ResidualFunction& f, Eigen::VectorXd& x,
                                 const SolverOptions& options);

// (J^T J)^-1 by SVD, with singular values below 1e-12 of the largest treated as zero (their
// directions then get zero variance and `rank` says how many were kept).
Eigen::MatrixXd inverse_normal_matrix(const Eigen::MatrixXd& jacobian, int* rank = nullptr);

}  // namespace loupe::calib
