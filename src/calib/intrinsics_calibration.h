#pragma once
// Zhang's camera intrinsics (paper 002, §III.A, eqs 6-8) through OpenCV's calibrateCameraExtended:
// K (fx, fy, cx, cy; no skew, as OpenCV) and the distortion terms from views of a planar target
// (board detections or given correspondences), with the standard deviations of the intrinsics,
// the per-view and overall RMS reprojection errors (as OpenCV's calibration sample computes them),
// the extrinsics of every view and the residuals. A hold-out check calibrates the two halves of
// the views separately and measures how far the two models' projections differ over the image,
// a direct view of how well the data pin the intrinsics down.
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/pinhole_camera.h"

namespace loupe::calib {

// The calibration choices, as OpenCV's calibrateCamera flags.
struct IntrinsicsCalibrationOptions {
  bool fix_aspect = false;      // CALIB_FIX_ASPECT_RATIO: fx / fy held at aspect_ratio
  double aspect_ratio = 1.0;    // fx / fy when fix_aspect
  bool zero_tangent = false;    // CALIB_ZERO_TANGENT_DIST: p1 = p2 = 0
  int radial_terms = 3;         // 2: k1, k2 (CALIB_FIX_K3); 3: k1-k3; 6: CALIB_RATIONAL_MODEL (k1-k6)
  bool fix_principal_point = false;  // CALIB_FIX_PRINCIPAL_POINT: (cx, cy) at the image centre
  // Levenberg-Marquardt termination (OpenCV's defaults: 30 iterations, DBL_EPSILON).
  int max_iterations = 30;
  double epsilon = 2.220446049250313e-16;

  void check() const;  // throws loupe::Error naming the bad option
  int opencv_flags() const;
  // The inverse of opencv_flags(), for files such as OpenCV's own left_intrinsics.yml. Throws
  // loupe::Error naming a flag it does not model (USE_INTRINSIC_GUESS, thin prism, tilt, ...).
  static IntrinsicsCalibrationOptions from_opencv_flags(int flags, double aspect_ratio = 1.0);
  // "+fix_aspect_ratio +zero_tangent_dist", or "none".
  std::string describe_flags() const;
};

// One view: object points (mm, target frame) and their image points (px), paired by index.
struct CalibrationView {
  std::string name;  // image file or "views[i]"
  std::vector<cv::Point3f> object_points;
  std::vector<cv::Point2f> image_points;
};

// A view that could not be used, and why (detection failed, unreadable image, ...).
struct FailedView {
  std::string name;
  std::string reason;
};

// Standard deviations of the intrinsics, from calibrateCameraExtended (zero for fixed parameters;
// with a fixed aspect ratio OpenCV estimates fy alone, and fx's is aspect_ratio times fy's).
struct IntrinsicsStdDeviations {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  std::vector<double> distortion;  // same length and order as IntrinsicsCalibration::distortion
  std::vector<double> opencv;      // OpenCV's full 18-vector (fx, fy, cx, cy, k1, k2, p1, p2, k3, k4-k6, s1-s4, tx, ty)
};

struct IntrinsicsCalibration {
  cv::Size image_size;
  int flags = 0;                  // the OpenCV flags passed to calibrateCamera
  cv::Matx33d camera_matrix;      // K
  std::vector<double> distortion; // k1, k2, p1, p2, k3 (5 terms) or with k4, k5, k6 (8, rational model)
  IntrinsicsStdDeviations std_deviations;
  double rms_px = 0;              // sqrt(sum of squared residuals / number of points)
  std::vector<double> per_view_rms_px;
  std::vector<cv::Vec3d> rvecs, tvecs;  // cam_from_target of each view (Rodrigues, mm)
  // measured - reprojected image point, per view and point (px).
  std::vector<std::vector<cv::Point2f>> residuals;

  // K and the 5 distortion terms. Throws loupe::Error when the rational model's k4-k6 are not all
  // zero, since PinholeIntrinsics cannot hold them.
  PinholeIntrinsics intrinsics() const;
  // Projects target points of a view with this calibration (cv::projectPoints).
  std::vector<cv::Point2f> project(const std::vector<cv::Point3f>& object_points, std::size_t view) const;
};

// Calibrates from the views (at least 1; each with >= 4 points, object and image points of equal
// count). Throws loupe::Error naming the view on bad input, and when OpenCV's solver fails or
// returns non-finite values.
IntrinsicsCalibration calibrate_intrinsics(const std::vector<CalibrationView>& views, cv::Size image_size,
                                           const IntrinsicsCalibrationOptions& options = {});

struct HoldOutOptions {
  int grid_step_px = 8;  // spacing of the sample pixels over the image
};

// The distance between two intrinsics models: each sample pixel (a grid over the image) is
// unprojected by one model, turned by the rotation between the two camera frames that best aligns
// the models' rays over the masked part (Kabsch; a rotation is absorbed by the extrinsics, so it
// is no disagreement of the intrinsics) and projected by the other, both directions; max and RMS
// of those distances over the whole image, and over the pixels the mask marks (the part of the
// image the calibration views covered, where the data constrain the models; outside it they
// extrapolate). Without a mask the rotation is fitted over the whole image.
struct ModelDifference {
  double rotation_deg = 0;  // the fitted rotation
  double max_px = 0, rms_px = 0;
  int samples = 0;
  int not_inverted = 0;  // sample pixels whose unprojection did not converge (left out)
  double covered_max_px = 0, covered_rms_px = 0;
  int covered_samples = 0;
};
// `covered`: CV_8U of image_size, non-zero where the covered statistics count; may be empty.
ModelDifference model_difference(const IntrinsicsCalibration& a, const IntrinsicsCalibration& b,
                                 cv::Size image_size, int grid_step_px, const cv::Mat& covered = {});

// Pixels inside the board (convex hull of its image points) of at least one view.
cv::Mat views_coverage_mask(const std::vector<CalibrationView>& views, cv::Size image_size);

// Two calibrations on disjoint halves of the views (even and odd indices, so that both halves span
// the capture sequence) and how far their projections differ (model_difference, with the
// coverage of all views as the mask).
struct HoldOutCheck {
  std::vector<std::size_t> views_a, views_b;  // indices into the views
  IntrinsicsCalibration a, b;
  double max_px = 0, rms_px = 0;  // over the whole image
  int samples = 0;
  int not_inverted = 0;
  double covered_max_px = 0, covered_rms_px = 0;  // over the part the views covered
  int covered_samples = 0;
  double rotation_deg = 0;  // the rotation fitted between the two halves' camera frames
};

// Throws loupe::Error when there are fewer than 4 views (2 per half).
HoldOutCheck hold_out_check(const std::vector<CalibrationView>& views, cv::Size image_size,
                            const IntrinsicsCalibrationOptions& options = {}, const HoldOutOptions& hold_out = {});

// Everything one calibration run produced, for the YAML file and the report.
struct IntrinsicsRun {
  std::string source;            // "9 x 6 chessboard (squares 25 mm)" / "points file P.json"
  std::string detection;         // how image points were found (empty for given correspondences)
  cv::Size board_size{0, 0};     // inner corners (chessboard) or squares (ChArUco); 0 x 0 for points
  double square_mm = 0;
  std::vector<CalibrationView> views;  // the views used, in order
  std::vector<FailedView> failed_views;
  IntrinsicsCalibrationOptions options;
  IntrinsicsCalibration calibration;
  std::optional<HoldOutCheck> hold_out;
  std::string hold_out_skipped;  // why there is no hold-out check
};

}  // namespace loupe::calib
