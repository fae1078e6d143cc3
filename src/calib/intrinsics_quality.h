#pragma once
// Is an intrinsics calibration good enough to stop capturing? The "Calibrate" light of OpenCV's
// interactive-calibration app: enough views, a low RMS reprojection error, and a 95 % confidence
// interval (1.96 sigma, from calibrateCameraExtended's standard deviations) within 5 % of each of
// fx, fy, cx, cy. And what to hold fixed when the data cannot determine it: a microscope's shallow
// depth of field allows little tilt, which leaves the aspect ratio and principal point weakly
// seen, and its narrow field leaves k3 and the tangential terms in the noise.
#include <string>
#include <vector>

#include "calib/board_coverage.h"
#include "calib/intrinsics_calibration.h"

namespace loupe::calib {

struct IntrinsicsQualityOptions {
  int min_views = 10;                  // views >= this
  double max_rms_px = 0.5;             // RMS reprojection error < this
  double sigma_multiplier = 1.96;      // the 95 % interval of a normal estimate
  double max_relative_interval = 0.05;  // sigma_multiplier * sigma / |value| < this, for fx, fy, cx, cy

  void check() const;  // throws loupe::Error naming the bad option
};

struct QualityCriterion {
  std::string name;  // "views", "rms", "fx", "fy", "cx", "cy"
  double value = 0;  // the view count, the RMS (px), or the relative interval (1.96 sigma / |value|)
  double limit = 0;
  bool pass = false;
  std::string describe() const;  // "fx: 1.96 sigma = 0.41 % of fx (limit 5 %): pass"
};

struct IntrinsicsQuality {
  bool ready = false;
  std::vector<QualityCriterion> criteria;  // views, rms, fx, fy, cx, cy, in this order
  // "ready: 12 views, RMS 0.11 px, fx fy cx cy within 5 %", or the first failing criterion and
  // what would help: "views: 5 of 10: capture 5 more".
  std::string reason;
};

IntrinsicsQuality intrinsics_quality(const IntrinsicsCalibration& calibration,
                                     const IntrinsicsQualityOptions& options = {});

struct IntrinsicsAdviceOptions {
  double low_skew_progress = 0.5;  // the Skew bar below this: the views are too close to square-on
  double sigma_multiplier = 1.96;  // a term is undetermined when sigma_multiplier * sigma > |term|
  double max_relative_interval = 0.05;  // cx, cy undetermined above this (as intrinsics_quality)
};

// One change of the calibration options and why the data call for it.
struct IntrinsicsAdvice {
  std::string change;  // "fix_aspect = true, aspect_ratio = 1"
  std::string reason;
  IntrinsicsCalibrationOptions options;  // the calibration's own options with this one change
};

// Advice, in this order (the first is the one to apply next; the others may vanish once it is),
// each given only when the calibration did not already make that choice:
// - zero the tangential terms when both p1 and p2 are undetermined;
// - drop k3 (radial_terms 2) when k3 is undetermined; with the rational model, drop k4-k6
//   (radial_terms 3) when any of them is;
// - fix the aspect ratio at 1 (square pixels) when the Skew bar is low: square-on views do not
//   separate fx from fy;
// - fix the principal point at the image centre when the Skew bar is low and cx or cy is
//   undetermined (its interval above max_relative_interval).
// The distortion terms come first because they trade off against the principal point.
// The calibration's options are read back from its flags (and fx / fy for a fixed aspect ratio).
std::vector<IntrinsicsAdvice> advise_intrinsics_options(const CoverageBars& coverage,
                                                        const IntrinsicsCalibration& calibration,
                                                        const IntrinsicsAdviceOptions& options = {});

}  // namespace loupe::calib
