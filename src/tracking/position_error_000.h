#pragma once
// Position errors of paper 000 (§III.C, eq 15, as the erratum reads it): in each side camera i the
// mean offset along the image u axis between B's side lines (L_ib4, L_ib5) and A's estimated
// feature lines (L_is1, L_is2, feature_lines_000.h); dv_ci = 0 (the lines are nearly parallel to
// v, so v carries nothing). The manipulator translation that explains [du_c2, 0, du_c3, 0] is
// pinv(J3) of it (eq 3).
#include <Eigen/Core>

#include "core/line2d.h"

namespace loupe::tracking {

// u of a line at image row v: -(B v + C) / A. Throws loupe::Error when the line is within
// 30 deg of horizontal (|A| < 0.5: a side line it is not).
double line_u_at(const Line2d& line, double v);

// Eq (15) for one camera: ((u_b4 - u_s1) + (u_b5 - u_s2)) / 2, each u taken at row v_ref (px; the
// lines are not exactly parallel, so the row is said: e.g. where B's tip meets A's top).
double position_error_u(const Line2d& b4, const Line2d& b5, const Line2d& s1, const Line2d& s2, double v_ref);

struct PositionError {
  Eigen::Vector4d image_error_px = Eigen::Vector4d::Zero();  // [du_c2, 0, du_c3, 0]: B minus A
  // pinv(J3) image_error: how far B stands from where A's feature lines want it (manipulator
  // frame, mm). The manipulator moves by -translation_mm to align.
  Eigen::Vector3d translation_mm = Eigen::Vector3d::Zero();
};

// Both cameras, then pinv(J3) (J3 in px/mm). Throws loupe::Error for a rank-deficient J3.
PositionError position_error(double du_c2, double du_c3, const Eigen::Matrix<double, 4, 3>& j3);

}  // namespace loupe::tracking
