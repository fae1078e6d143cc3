#pragma once
// The three-jaw microgripper in its sleeve with the triangular plate marker (paper 002, Section
// V.A, Fig. 5; numbers of Section VI.A(3)).
//
// Frame: origin at the gripper tip (where the jaws close, on the axis), +Y along the gripper axis
// pointing forward (towards the tip and the mating hole), +Z up, X = Y x Z. The frame is parallel
// to the world at the approach pose, so the paper's estimate tip = T' + (0, delta, r) holds in
// model coordinates: T' = (0, -delta, -r). The marker plate lies under the sleeve, its upper
// face in the plane z = -r touching the sleeve (the paper ignores the plate's thickness); it is
// wider than the sleeve and its apex overhangs the sleeve's end, so T1, T2, T3 stay visible
// from above.
#include "render/model.h"

namespace loupe::models {

struct GripperDims {
  // From the paper.
  double sleeve_tip_radius = 1.0;  // r
  double tip_offset = 3.6;         // delta: along the axis from T' to the gripper tip
  // Chosen.
  double sleeve_length = 22.0;
  double sleeve_front = -3.0;  // y of the sleeve's front face
  double marker_base = 3.0;    // |T1 T3|
  double marker_height = 2.6;  // from T' to T2 (forward): the apex stays visible at 45 deg
  double marker_thickness = 0.05;
  double jaw_root_y = -3.2;                            // jaws start inside the sleeve
  double jaw_inner_root = 0.35, jaw_inner_tip = 0.04;  // radius of the inner (gripping) face
  double jaw_outer_root = 0.75, jaw_outer_tip = 0.14;
  double jaw_width_root = 0.40, jaw_width_tip = 0.12;
  int sleeve_segments = 128;
};

Model make_microgripper(const GripperDims& dims = {});

}  // namespace loupe::models
