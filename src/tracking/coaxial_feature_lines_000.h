#pragma once
// Where B's side lines must lie in a side camera i (C2, C3) for B's axis to be on A's axis: the
// target lines of eq (15), from the parts' models placed coaxially instead of from A's groove
// points (eqs 13-14, feature_lines_000.h).
//
// Why not eqs 13-14: they put L_is1, L_is2 through the groove points P'_r, Q'_r, where B's side
// edges cross A's groove bottoms, found in the top camera C1.
// - Those points lie the clearance (10 um) out from B's corners along each lever, and the left-
//   and right-most of them sit on levers at different angles to camera i's view, so their
//   midpoint is not where B's silhouette midpoint is when B is coaxial: seen by C2 (along Y), lever
//   1's face is 10 um out on one side and levers 2-3's corners 5 um on the other, 2.5 um of bias in
//   X on paper 000's parts whatever the bench.
// - The groove points come from B's C1 corners, which C1's lines (over A's bright, defocused top)
//   put 1-10 px off on benches as made, and eq (14) carries 0.5-1 mm through J3i J2^+.
//
// Here everything is in camera i. A's axis is the middle of its outer silhouettes L_ia4, L_ia5 (a
// cylinder: they are symmetric about it, and blurred alike), and their distance, A's outer
// diameter, gives camera i's scale against the model's prediction. Where B's silhouettes lie
// from A's middle when the parts are coaxial (levers in the grooves) is the models' own: the
// caller predicts both parts' silhouettes in the believed scene with B put coaxial with A. B's
// turn about its axis relative to camera i's view moves that by about 0.7 um per 0.1 deg (its
// left silhouette is two lever corners that tie), which the orientation stages leave well below.
#include "core/line2d.h"
#include "tracking/feature_lines_000.h"

namespace loupe::tracking {

struct CoaxialFeatureInput {
  Line2d a_left, a_right;  // L_ia4, L_ia5 as measured in camera i (left: smaller u)
  double v_ref = 0.0;      // the row eq (15) compares at
  // Predicted in the believed scene with B coaxial with A, at v_ref (px): A's outer silhouettes,
  // and B's from the middle of A's.
  double predicted_a_left_u = 0.0, predicted_a_right_u = 0.0;
  double predicted_b_left_from_a_middle_px = 0.0, predicted_b_right_from_a_middle_px = 0.0;
};

// The target lines in `left`, `right`: L_ia4, L_ia5 moved along u (by left_displacement_px,
// right_displacement_px) to where B's silhouettes lie when coaxial, the predicted offsets scaled
// by A's measured over its predicted diameter. The C1 fields are left zero. Throws loupe::Error
// when A's silhouettes, measured or predicted, are not left then right at v_ref, or their ratio is
// more than 5 % from 1 (not the same part or camera).
FeatureLines coaxial_feature_lines(const CoaxialFeatureInput& input);

}  // namespace loupe::tracking
