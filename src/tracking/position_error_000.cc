#include "tracking/position_error_000.h"

#include <Eigen/SVD>
#include <cmath>

#include "core/error.h"

namespace loupe::tracking {

double line_u_at(const Line2d& line, double v) {
  const double n = std::hypot(line.a, line.b);
  if (!(n > 0.0) || std::abs(line.a) < 0.5 * n) {
    throw Error("position error: a side line must be within 60 deg of vertical (|A| >= 0.5)");
  }
  return -(line.b * v + line.c) / line.a;
}

double position_error_u(const Line2d& b4, const Line2d& b5, const Line2d& s1, const Line2d& s2, double v_ref) {
  return 0.5 * ((line_u_at(b4, v_ref) - line_u_at(s1, v_ref)) + (line_u_at(b5, v_ref) - line_u_at(s2, v_ref)));
}

PositionError position_error(double du_c2, double du_c3, const Eigen::Matrix<double, 4, 3>& j3) {
  if (!j3.allFinite()) throw Error("position error: J3 is not finite");
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(Eigen::MatrixXd(j3), Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd s = svd.singularValues();
  if (!(s(2) > 1e-8 * s(0))) throw Error("position error: J3 is rank-deficient");
  PositionError out;
  out.image_error_px << du_c2, 0.0, du_c3, 0.0;
  out.translation_mm = svd.solve(Eigen::VectorXd(out.image_error_px));
  return out;
}

}  // namespace loupe::tracking
