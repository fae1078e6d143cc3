#pragma once
// Where a camera's predictions really are. The bench file knows each camera's pose to tenths of a
// millimetre and a tenth of a degree (assets/benches/*.json, "truth"), which at 2.3 um/px shifts
// the parts' images by tens of pixels: more than the margin that keeps a line search on the right
// edge. So the first look at a camera searches wide, and finds the one image shift that puts the
// most predicted lines onto found edges at once; the pattern of several lines in two or more
// directions, not the nearest edge, decides, so that an edge beside the right one (the groove's
// L_ar beside the lever's L_br) cannot win. Later searches in that camera use the predictions
// shifted by it (shift_predictions) with the usual narrow margin.
//
// A shift is a camera's property (its pose), not a part's: found with B's lines, it serves A's.
#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "assembly/paper000_features.h"

namespace loupe::assembly {

struct ShiftSearchOptions {
  double search_margin_px = 160.0;  // how far a camera's predictions may be off
  int candidates_per_line = 6;      // edges kept per predicted line
  double inlier_px = 3.0;           // a line agrees with a shift when an edge lies this near,
  double scale_tolerance = 0.012;   // plus this fraction of its distance from the lines' centre
                                    // (the cameras' scale is known to 0.3 %: 5 px across 4 mm)
  double min_crossing_deg = 20.0;   // two lines define a shift when their angles differ by this
  int min_agreeing = 2;             // lines that must agree (and not all parallel, when any cross)
  FeatureMeasureOptions features;   // extractor and angle tolerance
  void check() const;               // throws loupe::Error naming the bad option
};

struct PredictionShift {
  std::string camera;
  Eigen::Vector2d shift_px = Eigen::Vector2d::Zero();  // add to the predictions (px)
  int lines_searched = 0, lines_agreeing = 0;
  double rms_px = 0.0;                                 // of the agreeing lines about the shift
  std::vector<std::string> agreeing;                   // their names
  std::string failure;                                 // why no shift was found
  bool ok() const { return failure.empty(); }
};

// The shift of `predicted` (the lines of one camera, in its frame `image`). Never throws for
// "not found": returns the failure. Throws loupe::Error for an empty image, lines of several
// cameras or bad options.
PredictionShift find_prediction_shift(const cv::Mat& image, const std::vector<PredictedLine>& predicted,
                                      const ShiftSearchOptions& options = {});

// The predictions moved by `shift` (px).
std::vector<PredictedLine> shift_predictions(const std::vector<PredictedLine>& predicted, const Eigen::Vector2d& shift);

}  // namespace loupe::assembly
