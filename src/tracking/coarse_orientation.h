#pragma once
// Coarse relative orientation of paper 000 (§III.A, eqs 7-8): the mean angle difference between
// B's and A's corresponding edge lines in each camera (C1: the lever faces L_br against the groove
// lines L_ar, r = 1..3; C2, C3: the side edges L_ibr against L_iar, r = 4, 5), and the platform
// rotation that explains them through inv(J1) (eq 1).
#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/line2d.h"

namespace loupe::tracking {

// Eqs (7), (8): (1/R) sum_r [angle(b_r) - angle(a_r)], with angle = atan2(-A, B). A line's angle
// holds modulo pi (its orientation is arbitrary), so each difference is wrapped into
// [-pi/2, pi/2) first. `what` names the camera in errors. Throws loupe::Error when the lists are
// empty or of different lengths.
double mean_line_angle_difference(const std::vector<Line2d>& b_lines, const std::vector<Line2d>& a_lines,
                                  const std::string& what);

// The median of the same differences (of two: their mean), for lists where one pair may be far
// off. Same checks and errors.
double median_line_angle_difference(const std::vector<Line2d>& b_lines, const std::vector<Line2d>& a_lines,
                                    const std::string& what);

struct CoarseOrientationLines {
  std::vector<Line2d> c1_b, c1_a;  // L_br, L_ar, r = 1..3 (pairs in the same order)
  // C1 by the median over the levers instead of eq (7)'s mean: a lever whose outer face stands
  // over A's bright, defocused top face has little contrast and its L_br can be 0.2 deg off,
  // which the mean of three passes on as 0.07 deg.
  bool c1_median = false;
  std::vector<Line2d> c2_b, c2_a;  // L_2b4, L_2b5 / L_2a4, L_2a5
  std::vector<Line2d> c3_b, c3_a;  // L_3b4, L_3b5 / L_3a4, L_3a5
};

struct CoarseOrientation {
  Eigen::Vector3d image_error_rad = Eigen::Vector3d::Zero();  // dtheta_c1, c2, c3: B minus A
  // inv(J1) image_error: the rotation (about X_w, Y_w, Z_w) the platform would have to make for
  // the stage that J1 was calibrated on to turn from A's orientation to B's. The platform moves
  // by -rotation_rad to cancel the error when it carries the part whose lines are b (and by
  // +rotation_rad when it carries A, as in the paper).
  Eigen::Vector3d rotation_rad = Eigen::Vector3d::Zero();
};

// Eqs (7), (8), then inv(J1). Throws loupe::Error naming the camera for bad line lists, or when
// J1 is singular.
CoarseOrientation coarse_orientation(const CoarseOrientationLines& lines, const Eigen::Matrix3d& j1);

}  // namespace loupe::tracking
