#pragma once
// Optical axes and view directions from the translation Jacobians (paper 000, §III.B, eqs 4-5).
// A translation along camera i's optical axis leaves its image still: J3i V_i = 0, J3i being
// camera i's two rows of J3 (C2: rows 0-1, C3: rows 2-3). Seen from the top camera C1, that
// translation moves the image along V_i' = J2 V_i.
#include <Eigen/Core>

namespace loupe::calib {

// Eq (4): the null vector of the 2x3 rows, scaled so that its third component is 1 (the paper's
// [A, B, 1] form). Throws loupe::Error when the rows are rank-deficient or the axis lies in the
// manipulator's XY plane (third component ~ 0), since the scaling is then undefined.
Eigen::Vector3d optical_axis(const Eigen::Matrix<double, 2, 3>& camera_rows);

// Eq (5), normalised: J2 V / |J2 V|. Sign convention: V as returned by optical_axis() (third
// component +1), so V' points where C1 sees a manipulator move with +Z along the optical axis.
// (Paper 000's printed V2' is the negative of this: a view direction holds only up to sign.)
Eigen::Vector2d view_direction(const Eigen::Matrix<double, 2, 3>& j2, const Eigen::Vector3d& axis);

}  // namespace loupe::calib
