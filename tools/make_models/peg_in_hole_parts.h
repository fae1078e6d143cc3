#pragma once
// The mating rod, its supporting block and the micropeg of paper 002 (Sections V.B, VI).
//
// Rod frame ("assembly frame", shared by mating_rod and support_block so that one world_from_part
// places both): origin at the hole centre on the rod's end face, +Y along the rod and hole axes
// into the rod (the insertion direction), +Z up (the world's Z_w at the nominal install),
// X = Y x Z. The end face with the hole faces -Y, towards the gripper and the eye-in-hand camera.
//
// Micropeg frame: origin at the tip (the end inserted first), +Y along the axis from the back end
// to the tip, the body on y in [-length, 0].
#include "render/model.h"

namespace loupe::models {

struct PegInHoleDims {
  // From the paper.
  double hole_diameter = 0.100;
  double peg_diameter = 0.080;
  double peg_length = 1.2;  // the paper's pegs are 1 to 1.4 mm
  // Chosen.
  double rod_diameter = 2.0;
  double rod_length = 10.0;
  double hole_depth = 1.5;  // flat-bottomed, deeper than the longest peg
  // Block under the rod (rod frame): top face touches the rod, the rod overhangs the front face.
  double block_width = 6.0;    // along X, centred
  double block_length = 8.0;   // along Y
  double block_height = 3.0;   // along Z
  double block_setback = 1.0;  // front face (-Y) behind the rod's end face
  int rod_segments = 128;      // 2.8 deg: chord error 0.30 um on the 2 mm rod
  int hole_segments = 32;      // 11.25 deg: 0.24 um on the 100 um hole
  int peg_segments = 32;       // 0.19 um on the 80 um peg
};

Model make_mating_rod(const PegInHoleDims& dims = {});
Model make_support_block(const PegInHoleDims& dims = {});
Model make_micropeg(const PegInHoleDims& dims = {});

}  // namespace loupe::models
