#include "calib/board_coverage.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/error.h"

namespace loupe::calib {
namespace {

std::string size_text(cv::Size s) { return std::to_string(s.width) + " x " + std::to_string(s.height); }

void check_image_size(cv::Size image_size, const char* what) {
  if (image_size.width <= 0 || image_size.height <= 0) {
    throw Error(std::string(what) + ": image size must be positive, got " + size_text(image_size));
  }
}

// Angle at b between a and c (radians).
double angle_at(cv::Point2d a, cv::Point2d b, cv::Point2d c) {
  const cv::Point2d ab = a - b, cb = c - b;
  const double n = std::hypot(ab.x, ab.y) * std::hypot(cb.x, cb.y);
  if (!(n > 0)) throw Error("board view params: degenerate board (outside corners coincide)");
  return std::acos(std::clamp(ab.dot(cb) / n, -1.0, 1.0));
}

// Where the board sits along one image axis; a board as wide as the image is centred by definition.
double position(double mean, double border, int extent) {
  const double free = extent - border;
  if (!(free > 0)) return 0.5;
  return std::clamp((mean - border / 2) / free, 0.0, 1.0);
}

CoverageBar bar(double lo, double hi, double range) {
  return {lo, hi, std::min(1.0, (hi - lo) / range)};
}

}  // namespace

cv::Size inner_corner_pattern(const BoardSpec& spec) {
  if (spec.detector == BoardDetector::kCharuco) return {spec.size.width - 1, spec.size.height - 1};
  return spec.size;
}

OutsideCorners outside_corners(const std::vector<cv::Point2f>& corners, cv::Size pattern) {
  if (pattern.width < 2 || pattern.height < 2) {
    throw Error("board outside corners: the pattern must have at least 2 x 2 inner corners, got " + size_text(pattern));
  }
  const std::size_t expected = static_cast<std::size_t>(pattern.area());
  if (corners.size() != expected) {
    throw Error("board outside corners: " + std::to_string(corners.size()) + " corners for a " + size_text(pattern) +
                " pattern (" + std::to_string(expected) +
                " expected): a partial detection has no outside corners; show the whole board");
  }
  const std::size_t w = static_cast<std::size_t>(pattern.width);
  return {corners[0], corners[w - 1], corners[expected - 1], corners[expected - w]};
}

BoardViewParams board_view_params(const std::vector<cv::Point2f>& corners, cv::Size pattern, cv::Size image_size) {
  check_image_size(image_size, "board view params");
  const OutsideCorners o = outside_corners(corners, pattern);
  double su = 0, sv = 0;
  for (std::size_t i = 0; i < corners.size(); ++i) {
    if (!std::isfinite(corners[i].x) || !std::isfinite(corners[i].y)) {
      throw Error("board view params: corner " + std::to_string(i) + " is not finite");
    }
    su += corners[i].x;
    sv += corners[i].y;
  }
  const double n = static_cast<double>(corners.size());
  // Half the cross product of the diagonals: the area of any simple quadrilateral.
  const cv::Point2d p = cv::Point2d(o.down_left) - cv::Point2d(o.up_right);
  const cv::Point2d q = cv::Point2d(o.down_right) - cv::Point2d(o.up_left);
  const double area = std::abs(p.x * q.y - p.y * q.x) / 2;
  const double border = std::sqrt(area);
  BoardViewParams v;
  v.x = position(su / n, border, image_size.width);
  v.y = position(sv / n, border, image_size.height);
  v.size = std::sqrt(area / (static_cast<double>(image_size.width) * image_size.height));
  v.skew = std::min(1.0, 2 * std::abs(CV_PI / 2 - angle_at(o.up_left, o.up_right, o.down_right)));
  return v;
}

double params_distance(const BoardViewParams& a, const BoardViewParams& b) {
  return std::abs(a.x - b.x) + std::abs(a.y - b.y) + std::abs(a.size - b.size) + std::abs(a.skew - b.skew);
}

bool CoverageBars::complete() const {
  return x.progress >= 1 && y.progress >= 1 && size.progress >= 1 && skew.progress >= 1;
}

CoverageBars coverage_bars(const std::vector<BoardViewParams>& views) {
  CoverageBars bars;
  bars.views = static_cast<int>(views.size());
  if (views.empty()) return bars;
  BoardViewParams lo = views[0], hi = views[0];
  for (const BoardViewParams& v : views) {
    lo = {std::min(lo.x, v.x), std::min(lo.y, v.y), std::min(lo.size, v.size), std::min(lo.skew, v.skew)};
    hi = {std::max(hi.x, v.x), std::max(hi.y, v.y), std::max(hi.size, v.size), std::max(hi.skew, v.skew)};
  }
  bars.x = bar(lo.x, hi.x, kCoverageRanges.x);
  bars.y = bar(lo.y, hi.y, kCoverageRanges.y);
  // Small boards and untilted ones are no coverage of their own: those bars count from 0.
  bars.size = bar(0, hi.size, kCoverageRanges.size);
  bars.skew = bar(0, hi.skew, kCoverageRanges.skew);
  bars.size.min = lo.size;
  bars.skew.min = lo.skew;
  return bars;
}

cv::Mat corner_heat_map(const std::vector<std::vector<cv::Point2f>>& views, cv::Size image_size, int cells) {
  check_image_size(image_size, "corner heat map");
  if (cells < 1) throw Error("corner heat map: cells must be >= 1, got " + std::to_string(cells));
  cv::Mat counts = cv::Mat::zeros(cells, cells, CV_32S);
  for (const std::vector<cv::Point2f>& corners : views) {
    for (const cv::Point2f& c : corners) {
      // The image spans [-0.5, size - 0.5) in OpenCV's pixel convention.
      const double fu = (c.x + 0.5) / image_size.width, fv = (c.y + 0.5) / image_size.height;
      if (!(fu >= 0 && fu < 1 && fv >= 0 && fv < 1)) continue;
      const int row = std::min(cells - 1, static_cast<int>(fv * cells));
      const int col = std::min(cells - 1, static_cast<int>(fu * cells));
      ++counts.at<int>(row, col);
    }
  }
  return counts;
}

}  // namespace loupe::calib
