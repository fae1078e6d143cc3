#pragma once
// How well a set of board views covers what Zhang's calibration needs, as ROS camera_calibration's
// calibrator measures it: each full detection of a planar board becomes four numbers in [0, 1]
// (X, Y: where the board is; Size: how much of the image it fills; Skew: how far it is tilted),
// the wizard's four bars are the spread of those numbers over the kept views, and a 10 x 10 heat
// map counts the kept corners per image cell (distortion needs corners out to the image corners).
#include <opencv2/core.hpp>
#include <vector>

#include "calib/board_detection.h"

namespace loupe::calib {

// The inner-corner grid of a board (corners per row x per column, the detector's row-major order):
// a chessboard's spec.size, or a ChArUco board's squares minus one each way.
cv::Size inner_corner_pattern(const BoardSpec& spec);

// The four outside corners, named as ROS names them, in the detector's order: corner 0, the end
// of the first row, the last corner and the start of the last row.
struct OutsideCorners {
  cv::Point2f up_left, up_right, down_right, down_left;
};

// Throws loupe::Error for a pattern smaller than 2 x 2 or a partial list (corners.size() !=
// pattern.area(): a partial detection has no outside corners).
OutsideCorners outside_corners(const std::vector<cv::Point2f>& corners, cv::Size pattern);

struct BoardViewParams {
  double x = 0, y = 0, size = 0, skew = 0;  // each in [0, 1]
};

// ROS's definitions, with area = area of the outside-corner quadrilateral and border = sqrt(area):
//   X = clamp((mean u - border / 2) / (width - border), 0, 1), Y likewise with v and the height,
//   Size = sqrt(area / (width * height)),
//   Skew = min(1, 2 |pi/2 - angle at up_right between up_left and down_right|).
// A board whose border reaches the image width (height) has nowhere to move: X (Y) is 0.5.
// Throws loupe::Error for a partial list, a non-positive image size, non-finite corners or a
// degenerate board (two outside corners on top of each other).
BoardViewParams board_view_params(const std::vector<cv::Point2f>& corners, cv::Size pattern, cv::Size image_size);

// L1 distance over X, Y, Size and Skew (ROS keeps a view only if it is > 0.2 from every kept one).
double params_distance(const BoardViewParams& a, const BoardViewParams& b);

// The full ranges the bars are measured against (ROS's param_ranges).
inline constexpr BoardViewParams kCoverageRanges{0.7, 0.7, 0.4, 0.5};

struct CoverageBar {
  double min = 0, max = 0;  // over the kept views (for drawing the spread)
  double progress = 0;      // in [0, 1]
};

// X and Y: (max - min) / range. Size and Skew count from 0 as ROS does ("don't reward small size or
// skew"): max / range. Each clamped to 1; all zero for no views.
struct CoverageBars {
  CoverageBar x, y, size, skew;
  int views = 0;
  bool complete() const;  // every bar at 1
};
CoverageBars coverage_bars(const std::vector<BoardViewParams>& views);

// Corner counts per cell of a cells x cells grid over the image (CV_32S, row = v cell, col = u cell),
// over every view's corners; partial detections count too. Corners outside the image are not
// counted. Throws loupe::Error for a non-positive image size or cells < 1.
inline constexpr int kHeatMapCells = 10;
cv::Mat corner_heat_map(const std::vector<std::vector<cv::Point2f>>& views, cv::Size image_size,
                        int cells = kHeatMapCells);

}  // namespace loupe::calib
