#pragma once
// How far a peg's axis lies from a hole's axis across one camera's view, from that camera's image
// alone: paper 002's eye-to-hand cameras, CCD-1 from above (world X) and CCD-2 from the side
// (world Z), with the peg's tip held just before the hole's entrance.
//
// The rod (the hole's cylinder) and the peg both run along the insertion direction and are seen
// side by side, so the offset is a difference of image positions a few hundred pixels apart, and
// the camera's own mounting error moves both alike and cancels. That is what eye-in-hand CCD-3
// cannot give: its 45-degree view sees y + z of the hole, not z apart, so an error in the rod's or
// the tip's assumed depth along Y becomes a Z error of the same size.
//
// Each cylinder is first located by its axis, the midline of its two silhouettes
// (tracking::find_bright_rod_axis). With `side` 0 the axes are the answer; that suits cylinders lit
// evenly about the view (CCD-1 under its ring light). Lit from one side (CCD-2: the scene's lights
// come from above) the shaded silhouette fades into the background and a thin peg's midline moves
// towards the light (0.6-1.9 px measured); with `side` the profiles are fitted instead. The rod's
// face and the peg's end are found along the axes (tracking::find_bright_rod_end; the peg's where
// the gap to the face as found puts it). Behind the face, each station's profile across the rod's
// lit and shaded silhouettes is fitted as a blurred step with a ramp inside
// (tracking::fit_shaded_edge; the blur fitted on the lit one): the lit line over a long stretch,
// the rod's diameter as the shaded points' distance from it (which also gives the scale: the
// nominal camera's is off by its focal length's error, 3 um on the rod's radius at 0.3 %). Before
// the peg's end, each station's whole profile across the peg is fitted as a shaded bar of the
// peg's diameter with that blur, its brightness quadratic across it (tracking::fit_shaded_bar: the
// peg is brightest just inside its lit silhouette; a linear one put the peg 3 um towards the light
// on average over 24 benches, the quadratic 1.5 um), and the peg's middles are measured against
// the rod's middle line, extended to them.
#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>

#include "core/camera.h"
#include "tracking/bright_rod_axis.h"

namespace loupe::assembly {

struct CoaxialOffsetSearch {
  // As believed: a nominal pose is enough, the searches span its error.
  Camera camera;
  Eigen::Vector3d hole_centre{0, 0, 0};  // world, on the rod's end face
  Eigen::Vector3d hole_axis{0, 1, 0};    // world, unit, from the face into the rod
  double rod_radius_mm = 1.0;
  Eigen::Vector3d peg_tip{0, 0, 0};      // world, predicted
  Eigen::Vector3d peg_axis{0, 1, 0};     // world, unit, from the peg's back towards its tip
  double peg_radius_mm = 0.04;
  Eigen::Vector3d across{1, 0, 0};       // the world direction the offset is measured along
  // The stretches of each cylinder used (mm along its axis): the rod behind its face, clear of the
  // face's rim and of what it rests on; the peg's free stretch before its tip, clear of the jaws.
  double rod_from_mm = 0.1, rod_to_mm = 0.9;
  // side != 0: the rod's lit silhouette runs on to here (nothing it rests on is on that side).
  // Its line is extended some 100 px to the peg, and the slope of a 0.8 mm stretch followed the
  // pixels' staircase: 0.5 px at the peg for 0.1 px of the rod's motion.
  double rod_lit_to_mm = 3.0;
  double peg_from_mm = 0.65, peg_to_mm = 0.1;
  double search_px = 60.0;  // how far across its prediction each axis may lie
  // The rod is found first, this far across its prediction over its stretch from rod_from_mm to
  // rod_search_to_mm (nothing else in view is a pair of silhouettes its width apart); where
  // side != 0 everything else is then searched about where its face is found.
  double rod_search_px = 150.0, rod_search_to_mm = 2.0;
  // side != 0: how far along its axis from the prediction the rod's face and the peg's end are
  // searched (the peg's no farther than its free stretch: the jaws behind it end in a fall too).
  double face_search_px = 120.0, peg_end_search_px = 35.0;
  double min_step = 2.0;    // each silhouette's grey-level change over 2 px
  // 0: the axes. +1 (-1): the silhouettes on the +across (-across) side (see above).
  int side = 0;
};

struct CoaxialOffset {
  // The peg's axis minus the hole's, along `across` (mm): with side 0 where the rod's face cuts
  // the rod's axis in the image, else at the peg's middles. And its one sigma from the scatter of
  // the fits (the axes', or the rod's lit line with the lever of extending it to the peg and its
  // diameter's, and the peg's middles'), at least 0.1 px for each cylinder: the fitted edges of
  // rendered bars are off by up to 0.07 px with where an edge falls in its pixel
  // (coaxial_offset_test), which no scatter shows.
  double offset_mm = 0.0;
  double sigma_mm = 0.0;
  double offset_px = 0.0, px_per_mm = 0.0;
  tracking::RodAxis rod, peg;  // the axes (which locate the silhouettes where side != 0)
  // side != 0: the stations used on the rod's sparser silhouette, and on the peg's middle.
  int rod_edge_points = 0, peg_edge_points = 0;
  double edge_sigma_px = 0.0;   // side != 0: the blur fitted on the rod's lit silhouette
  double rod_diameter_px = 0.0;  // side != 0: between its fitted silhouettes; px_per_mm is this over the diameter
  Eigen::Vector2d rod_face_px{0, 0}, peg_end_px{0, 0};  // side != 0: where they were found
  std::string failure;  // empty when measured
  bool ok() const { return failure.empty(); }
};

// `grey`: CV_8UC1. Throws loupe::Error for a telecentric camera, directions that are not unit or
// an `across` along the view (the camera cannot see it); a cylinder not found is a failure.
CoaxialOffset measure_coaxial_offset(const cv::Mat& grey, const CoaxialOffsetSearch& search);

}  // namespace loupe::assembly
