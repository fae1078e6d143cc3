#pragma once
// Where a bright rod (a micropeg) ends along its image axis: the steepest fall of brightness
// (bright rod behind, darker background ahead) along the axis, sub-pixel: the peg's tip in paper
// 002's eye-in-hand view.
#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>

#include "core/line2d.h"

namespace loupe::tracking {

struct RodEndSearch {
  Eigen::Vector2d around{0, 0};  // the predicted end (px); projected onto the axis
  double search_px = 60.0;       // how far along the axis either side of it
  double min_step = 2.0;         // the fall's grey levels over 2 px
  double smoothing_px = 1.0;     // Gaussian sigma before sampling
};

struct RodEnd {
  Eigen::Vector2d end_px{0, 0};
  double step = 0.0;     // the fall found (grey levels over 2 px)
  std::string failure;   // empty when found
  bool ok() const { return failure.empty(); }
};

// `axis` is directed towards the end (RodAxis::axis). `grey`: CV_8UC1. Throws loupe::Error for
// another type or a non-positive search; an end not found is a failure with the reason.
RodEnd find_bright_rod_end(const cv::Mat& grey, const Line2d& axis, const RodEndSearch& search);

}  // namespace loupe::tracking
