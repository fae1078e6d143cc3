#pragma once
// The closed-form linear initialisation of paper 002's virtual calibration (§III.B): with
// beta = gamma = 0 and K known (the step-1 intrinsics), solve for (E_x, E_y, E_z, alpha).
//
// A model point X lies on the plane back-projected from its image line l (a u + b v + c = 0, in
// ideal pixels): l^T K c(X) = 0, where c(X) = diag(1,-1,-1) Rx(alpha)^T (X - E). With
// m = diag(1,-1,-1) K^T l this is
//   m1 X1 + cos(a) (m2 X2 + m3 X3) + sin(a) (m2 X3 - m3 X2) - m1 E1 - m2 q1 - m3 q2 = 0,
//   q1 = cos(a) E2 + sin(a) E3,  q2 = cos(a) E3 - sin(a) E2,
// linear in (cos a, sin a, E1, q1, q2): two equations per pair (both model points), solved in
// least squares. alpha = atan2(sin a, cos a); E is then re-solved linearly with alpha fixed
// ((Rx(alpha) m)^T E = (Rx(alpha) m)^T X). Model points are centred on their mean first, for
// conditioning. Exact on noise-free data from a camera with beta = gamma = 0.
#include <vector>

#include "calib/line_pairs.h"
#include "calib/virtual_line_model.h"
#include "core/pinhole_camera.h"

namespace loupe::calib {

// `pairs` in ideal pixels (see undistort_line_pairs). The result's alpha_x, alpha_y, s are those
// of `intrinsics`, beta = gamma = 0. Throws loupe::Error for fewer than 3 pairs, a degenerate
// system (e.g. all model lines parallel) or a solution with the scene behind the camera.
VirtualPsi linear_initialisation(const std::vector<LinePair>& pairs, const PinholeIntrinsics& intrinsics);

}  // namespace loupe::calib
