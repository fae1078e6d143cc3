#pragma once
// Paper 000's image features on a bench (§III): which edge of which part to look for in which
// camera, predicted from the nominal scene at the commanded stage positions, and measured with the
// line extractor inside a region of interest around the prediction, so that each search takes the
// right edge (the lever's L_br, not the groove's L_ar). Pairing lines with model edges is a
// procedure's business, hence here in assembly; the estimators (tracking/pose_estimation_000.h,
// calib/image_jacobians.h) only ever see the measured lines.
//
// Lines, by the paper's names:
//   C1, B: L_b1..3 (lever outer faces, through P_r and Q_r), L_p1..3 and L_q1..3 (the levers' side
//          edges through P_r and Q_r), on the levers' top face.
//   C1, A: L_a1..3 (groove bottoms on A's top face, datums groove_1..3); A's outer contour.
//   C2, C3, B: L_ib4 / L_ib5 (B's left / right silhouette: the vertical edges of the left- and
//          right-most lever corners), L_ib_tip (B's tip face seen edge-on).
//   C2, C3, A: L_ia4 / L_ia5 (A's outer silhouette, left / right), near A's top.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/line2d.h"
#include "hw/bench_config.h"
#include "render/scene.h"
#include "tracking/line_extractor.h"

namespace loupe::assembly {

// The nominal scene after the stages moved by `travel` (axis name -> travel from the initial
// position, mm or rad), as the bench file's nominal kinematics put it (the truth is not used):
// every model and camera a stage carries moves by its axes' motions, stages from the base out.
// Axes not in `travel` have not moved. Throws loupe::Error naming an axis the bench has not got.
Scene nominal_scene_after(const hw::BenchConfig& config, const std::map<std::string, double>& travel);

struct PredictedLine {
  std::string name;             // "L_b1", "L_2b4", ...
  std::string camera;           // "C1", ...
  Eigen::Vector2d p1, p2;       // the expected visible segment (px)
  Line2d line;                  // through p1, p2
};

struct Paper000Geometry {
  std::string model_a = "A", model_b = "B";
  std::string top_camera = "C1";
  std::vector<std::string> side_cameras = {"C2", "C3"};
  double a_outer_radius_mm = 2.0;  // assets/models/README.md
  int levers = 3;
  double lever_top_z_mm = 4.0;     // B's levers run from its tip z = 0 to here
  // The part of each side edge L_pr, L_qr searched (mm inwards from the corner, along the lever):
  // it stops short of the corner and of the helix in the middle.
  double side_edge_from_mm = 0.08, side_edge_to_mm = 0.55;
  // Heights (model z) of the visible part of B's and A's silhouettes in the side cameras.
  double b_side_from_z_mm = 0.3, b_side_to_z_mm = 3.0;
  // A's are clipped to the image less image_margin_px (the image shows about 1 mm of A).
  double a_side_from_z_mm = 20.0, a_side_to_z_mm = 29.9;
  double image_margin_px = 30.0;
  // The part of B's tip line searched, as fractions of the way from its left to its right
  // silhouette: the left lever's bottom face, short of the helix core's end in the middle.
  double b_tip_from = 0.06, b_tip_to = 0.28;
};

// Predictions in `scene` (typically nominal_scene_after(...)). Throws loupe::Error naming a
// model, datum or camera the scene has not got.
std::vector<PredictedLine> predict_b_lines(const Scene& scene, const Paper000Geometry& geometry = {});
std::vector<PredictedLine> predict_a_lines(const Scene& scene, const Paper000Geometry& geometry = {});

struct PredictedCircle {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  double radius_px = 0.0;
};
// A's outer contour in the top camera (its top face's rim).
PredictedCircle predict_a_contour(const Scene& scene, const Paper000Geometry& geometry = {});

struct MeasuredLine {
  PredictedLine predicted;
  std::optional<tracking::ExtractedLine> found;  // nullopt: not found (see failure)
  std::string failure;
};

struct FeatureMeasureOptions {
  double roi_margin_px = 45.0;        // either side of the predicted segment, across it (not along)
  double angle_tolerance_rad = 4.0 * 3.14159265358979 / 180.0;
  double max_offset_px = 40.0;        // from the predicted line
  // A found segment must be at least this fraction of the predicted one: a short piece (a blurred
  // corner, the end of another edge) is not the line.
  double min_length_fraction = 0.4;
  tracking::LineExtractorOptions extractor = default_extractor();
  // Lines whose name ends with one of these are searched again, where no long enough segment was
  // found, by grey-level profiles across the prediction (tracking/profile_edge_search.h): the edge
  // where most stations agree. B's tip line: a side camera sees B's bottom as the lowest of its
  // levers' and core's bottom faces, which blur differently at their depths, so that edge steps
  // by a few px where one face takes over from the next, and a Hough segment along it fell short
  // of min_length_fraction on some benches as made, failing the Jacobian run. Its angle is not
  // used (fit_silhouette_pairs turns it with B's sides), only where it lies.
  std::vector<std::string> profile_fallback_lines = {"b_tip"};
  double profile_blur_px = 1.5;   // the smoothing before the profiles
  double profile_min_step = 10.0;  // grey levels over 2 px
  // The line extractor's defaults with lower Canny thresholds (10 / 25): in C1, a lever's edge
  // over A's out-of-focus top face is a step of only 10-20 grey levels (both faces are bright
  // metal under the ring light), against about 1.5 grey levels of sensor noise.
  static tracking::LineExtractorOptions default_extractor();
};

// Searches each predicted line in `image` (the camera's frame). Lines not found are returned with
// the extractor's reason; nothing is dropped silently.
std::vector<MeasuredLine> measure_lines(const cv::Mat& image, const std::vector<PredictedLine>& predicted,
                                        const FeatureMeasureOptions& options = {});

// The measured line called `name`; throws loupe::Error naming it (and why it was not found).
const tracking::ExtractedLine& found_line(const std::vector<MeasuredLine>& lines, const std::string& name);

// Predictions of one camera, in the order given.
std::vector<PredictedLine> lines_of_camera(const std::vector<PredictedLine>& lines, const std::string& camera);

}  // namespace loupe::assembly
