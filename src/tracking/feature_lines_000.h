#pragma once
// The invisible feature lines of A for position alignment (paper 000, §III.C, eqs 13-14). A side
// camera i (C2, C3) sees A's outer silhouette lines L_ia4, L_ia5, but B must be aligned to the
// lines L_is1, L_is2 through A's groove points P'_r, Q'_r (where the lever corners go), which it
// cannot see. They are found in the top camera C1: in the frame {I_1Ci} of eq (13), whose first
// axis is camera i's view direction V_i' (eq 5), the point with the largest v_bar is the left-most
// in camera i. The displacement from A's left silhouette point Q_iL (A's outer contour crossed by
// the line through its centre across V_i') to the left-most of P'_r, Q'_r is carried into camera
// i by J3i J2^+ (eq 14); L_is1 is L_ia4 shifted by it (same A, B; new C). Likewise right.
//
// Two readings of the paper, said here: (1) eq (14) applies J2^+ to differences of {I_1Ci}
// coordinates; J2 maps to C1's own image coordinates, so the difference is taken in C1's image
// (rotating the {I_1Ci} difference back; the same thing when V_i' = (1, 0)). (2) P'_r, Q'_r are
// L_pr, L_qr crossed with L_ar after translating B's lines by the fine-orientation translation
// (u_t, v_t) (B's image was taken elsewhere than A's; without it P'_r would slide along L_ar by
// B's position error).
#include <Eigen/Core>
#include <vector>

#include "core/line2d.h"
#include "tracking/fine_orientation.h"

namespace loupe::tracking {

// V_i' up to sign is what eq (5) gives; the paper's rule "largest v_bar = left-most in camera i"
// fixes the sign: flipped here, if needed, so that moving across V_i' towards larger v_bar moves
// the image of camera i towards smaller u (through J3i J2^+). j3_rows: camera i's rows of J3.
Eigen::Vector2d oriented_view_direction(const Eigen::Vector2d& view_direction, const Eigen::Matrix<double, 2, 3>& j2,
                                        const Eigen::Matrix<double, 2, 3>& j3_rows);

// J3i J2^+: a displacement in C1's image to the displacement it makes in camera i's image.
// Throws loupe::Error when J2 has rank < 2.
Eigen::Matrix2d c1_to_side_camera(const Eigen::Matrix<double, 2, 3>& j2, const Eigen::Matrix<double, 2, 3>& j3_rows);

// A's groove points P'_r = L_pr' x L_ar and Q'_r = L_qr' x L_ar, L_pr' being L_pr translated by
// -translation (see (2) above). Throws loupe::Error for mismatched lists or parallel lines.
std::vector<LeverCorners> groove_points(const std::vector<LeverLines>& b_levers, const std::vector<Line2d>& groove_lines,
                                        const Eigen::Vector2d& translation);

struct FeatureLineInput {
  std::vector<LeverCorners> groove_points;       // P'_r, Q'_r in C1 (px)
  Eigen::Vector2d a_centre_c1 = Eigen::Vector2d::Zero();  // centre of A's outer contour in C1 (px)
  double a_outer_radius_px = 0.0;                // its radius in C1 (px)
  Eigen::Vector2d view_direction = Eigen::Vector2d::UnitX();  // V_i', oriented as above
  Eigen::Matrix<double, 2, 3> j2 = Eigen::Matrix<double, 2, 3>::Zero();       // px/mm
  Eigen::Matrix<double, 2, 3> j3_rows = Eigen::Matrix<double, 2, 3>::Zero();  // camera i's rows
  Line2d a_left, a_right;                        // L_ia4, L_ia5 in camera i
};

struct FeatureLines {
  Line2d left, right;                 // L_is1, L_is2 in camera i
  Eigen::Vector2d left_displacement_px = Eigen::Vector2d::Zero();   // [du_is1, dv_is1] (eq 14)
  Eigen::Vector2d right_displacement_px = Eigen::Vector2d::Zero();  // [du_is2, dv_is2]
  Eigen::Vector2d q_left_c1, q_right_c1;          // Q_iL, Q_iR (C1 px)
  Eigen::Vector2d left_point_c1, right_point_c1;  // the left-/right-most of P'_r, Q'_r (C1 px)
};

// Eqs (13), (14). Throws loupe::Error for no groove points, a non-positive radius or a bad view
// direction.
FeatureLines feature_lines(const FeatureLineInput& input);

// The point equidistant from the lines (A's centre from its three groove lines L_ar in C1, which
// lie at one radius from the axis): least squares on (u, v, rho) with A_r u + B_r v + C_r = -rho.
// The lines' normals must all point away from the centre (or all towards it), as lines oriented
// consistently around it (e.g. all counter-clockwise) do. Throws loupe::Error for fewer than 3
// lines or lines that do not fix a point.
Eigen::Vector2d centre_of_lines(const std::vector<Line2d>& lines);

// The line shifted by (du, dv): A (u - du) + B (v - dv) + C = 0.
Line2d shifted(const Line2d& line, const Eigen::Vector2d& displacement);

}  // namespace loupe::tracking
