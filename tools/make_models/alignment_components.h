#pragma once
// Components A (grooved tube) and B (helix with three limit levers) of paper 000, Section II.B.
// Frame of both: Z is the component axis, the bottom face at z = 0 and the top at z = height;
// lever r / groove r (r = 1, 2, 3) is centred on the direction at (r - 1) * 120 deg from +X,
// counter-clockwise seen from +Z. B is inserted into A from above (B's tip, z = 0, enters A's
// top, z = height) with the two axes and the lever/groove directions coinciding.
#include "render/model.h"

namespace loupe::models {

struct AlignmentDims {
  // From the paper.
  double height = 30.0;                // both components
  double lever_circle_diameter = 3.0;  // the six lever corners P_r, Q_r in the top view
  double lever_chord = 0.6;            // |P_r Q_r|
  double helix_diameter = 1.0;         // crest diameter of B's helical ridge
  double clearance = 0.010;            // lever to groove, on each face
  // Chosen.
  double helix_root_diameter = 0.8;
  double helix_pitch = 1.0;        // right-handed
  double lever_length = 4.0;       // along Z, from B's tip
  double lever_root_radius = 0.2;  // levers start inside the helix core (overlapping shells)
  double bore_diameter = 1.2;      // A's inner wall
  double outer_diameter = 4.0;     // A
  double gap_width = 0.4;          // A's slot, parallel walls, centred at 60 deg
  double gap_depth = 2.0;          // from A's top
  int helix_columns = 72;          // 5 deg: chord error 0.48 um on the 1.0 mm crest
  int helix_rows_per_pitch = 18;   // 20 deg of ridge phase: <= 0.76 um off the true surface
  int tube_segments = 144;         // 2.5 deg: 0.48 um on the 4.0 mm outer wall

  double lever_half_width() const { return lever_chord / 2; }
  // Distance from the axis to the flat outer face of a lever (the line P_r Q_r).
  double lever_outer_distance() const;
  double groove_half_width() const { return lever_half_width() + clearance; }
  double groove_bottom_distance() const { return lever_outer_distance() + clearance; }
};

Model make_component_a(const AlignmentDims& dims = {});
Model make_component_b(const AlignmentDims& dims = {});

}  // namespace loupe::models
