#pragma once
// The image axis of a bright rod (a micropeg, a fibre) on a darker background, from grey-level
// profiles across a predicted axis. At each station the profile's steepest rise and steepest fall
// a rod's width apart are its two silhouettes; their midpoint lies on the axis whatever the
// (symmetric) blur, where a line fitted to each silhouette alone follows the defocus and the
// shading (a Hough-style line on a 10 px soft edge wandered by 3-5 px from frame to frame).
// Stations off the rod (beyond its end, on the jaws behind it) fail the width test and drop out;
// the midpoints that agree are fitted with one line.
#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>

#include "core/line2d.h"

namespace loupe::tracking {

struct RodAxisSearch {
  Eigen::Vector2d from{0, 0}, to{0, 0};  // the predicted axis over the stretch to measure (px)
  double search_px = 30.0;               // how far across the prediction the axis may lie
  double expected_width_px = 20.0;       // the rod's apparent diameter
  double width_tolerance = 0.35;         // accepted widths: expected x (1 -+ this)
  double min_step = 3.0;                 // each silhouette's grey-level change over 2 px
  double station_spacing_px = 3.0;
  double smoothing_px = 1.0;             // Gaussian sigma before the profiles
  int min_stations = 8;
};

struct RodAxis {
  Line2d axis;                 // directed like from -> to
  double width_px = 0.0;       // median over the stations used
  double rms_px = 0.0;         // of the midpoints about the axis
  int stations = 0, used = 0;  // sampled, and on the fitted axis
  std::string failure;         // empty when found
  bool ok() const { return failure.empty(); }
};

// `grey`: CV_8UC1 or CV_32FC1. Throws loupe::Error for another type, a zero-length prediction or
// non-positive sizes; a rod not found is a failure with the reason, not an exception.
RodAxis find_bright_rod_axis(const cv::Mat& grey, const RodAxisSearch& search);

}  // namespace loupe::tracking
