#include "tracking/feature_lines_000.h"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <cmath>

#include "core/error.h"

namespace loupe::tracking {

Eigen::Matrix2d c1_to_side_camera(const Eigen::Matrix<double, 2, 3>& j2, const Eigen::Matrix<double, 2, 3>& j3_rows) {
  const Eigen::Matrix2d jjt = j2 * j2.transpose();
  if (!j2.allFinite() || !(std::abs(jjt.determinant()) > 1e-12 * jjt.trace() * jjt.trace())) {
    throw Error("feature lines: J2 has rank < 2");
  }
  const Eigen::Matrix<double, 3, 2> j2_pinv = j2.transpose() * jjt.inverse();
  return j3_rows * j2_pinv;
}

Eigen::Vector2d oriented_view_direction(const Eigen::Vector2d& view_direction, const Eigen::Matrix<double, 2, 3>& j2,
                                        const Eigen::Matrix<double, 2, 3>& j3_rows) {
  if (!view_direction.allFinite() || view_direction.norm() == 0.0) {
    throw Error("feature lines: the view direction is zero or not finite");
  }
  const Eigen::Vector2d d = view_direction.normalized();
  const Eigen::Vector2d across(-d.y(), d.x());  // the v_bar axis of eq (13) in C1's image
  const double du = (c1_to_side_camera(j2, j3_rows) * across)(0);
  if (du == 0.0) throw Error("feature lines: camera i's u does not change across its view direction");
  return du > 0.0 ? Eigen::Vector2d(-d) : d;
}

Line2d shifted(const Line2d& line, const Eigen::Vector2d& displacement) {
  return {line.a, line.b, line.c - line.a * displacement.x() - line.b * displacement.y()};
}

std::vector<LeverCorners> groove_points(const std::vector<LeverLines>& b_levers, const std::vector<Line2d>& groove_lines,
                                        const Eigen::Vector2d& translation) {
  if (b_levers.empty() || b_levers.size() != groove_lines.size()) {
    throw Error("groove points: " + std::to_string(b_levers.size()) + " levers but " +
                std::to_string(groove_lines.size()) + " groove lines");
  }
  std::vector<LeverCorners> out;
  for (std::size_t r = 0; r < b_levers.size(); ++r) {
    const auto p = intersection(shifted(b_levers[r].p, -translation), groove_lines[r], 1e-6);
    const auto q = intersection(shifted(b_levers[r].q, -translation), groove_lines[r], 1e-6);
    if (!p || !q) {
      throw Error("groove points: lever " + std::to_string(r + 1) + "'s side line is parallel to L_a" +
                  std::to_string(r + 1));
    }
    out.push_back({*p, *q});
  }
  return out;
}

Eigen::Vector2d centre_of_lines(const std::vector<Line2d>& lines) {
  if (lines.size() < 3) throw Error("centre of lines: needs at least 3 lines");
  Eigen::MatrixXd m(lines.size(), 3);
  Eigen::VectorXd rhs(lines.size());
  for (std::size_t r = 0; r < lines.size(); ++r) {
    const Line2d l = Line2d::from_coefficients(lines[r].a, lines[r].b, lines[r].c);
    m.row(r) << l.a, l.b, 1.0;
    rhs(r) = -l.c;
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(m, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd s = svd.singularValues();
  if (!(s(2) > 1e-6 * s(0))) throw Error("centre of lines: the lines do not fix a point");
  const Eigen::Vector3d x = svd.solve(rhs);
  return x.head<2>();
}

FeatureLines feature_lines(const FeatureLineInput& in) {
  if (in.groove_points.empty()) throw Error("feature lines: no groove points P'_r, Q'_r");
  if (!(in.a_outer_radius_px > 0.0)) throw Error("feature lines: A's outer radius must be > 0 px");
  if (!in.view_direction.allFinite() || in.view_direction.norm() == 0.0) {
    throw Error("feature lines: the view direction is zero or not finite");
  }
  FeatureLines out;
  // Eq (13): v_bar = -dv u + du v; only the ordering along v_bar is needed.
  const Eigen::Vector2d d = in.view_direction.normalized();
  const Eigen::Vector2d across(-d.y(), d.x());
  double vmax = -1e300, vmin = 1e300;
  for (const LeverCorners& c : in.groove_points) {
    for (const Eigen::Vector2d& x : {c.p, c.q}) {
      const double v_bar = view_frame_from_image(d, x).y();
      if (v_bar > vmax) vmax = v_bar, out.left_point_c1 = x;
      if (v_bar < vmin) vmin = v_bar, out.right_point_c1 = x;
    }
  }
  out.q_left_c1 = in.a_centre_c1 + in.a_outer_radius_px * across;
  out.q_right_c1 = in.a_centre_c1 - in.a_outer_radius_px * across;
  // Eq (14), taking the difference in C1's image coordinates (see the header).
  const Eigen::Matrix2d m = c1_to_side_camera(in.j2, in.j3_rows);
  out.left_displacement_px = m * (out.left_point_c1 - out.q_left_c1);
  out.right_displacement_px = m * (out.right_point_c1 - out.q_right_c1);
  out.left = shifted(in.a_left, out.left_displacement_px);
  out.right = shifted(in.a_right, out.right_displacement_px);
  return out;
}

}  // namespace loupe::tracking
