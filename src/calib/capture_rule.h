#pragma once
// The calibration wizard's auto-capture: fed one camera frame at a time with its board detection,
// it says whether to keep the frame as a calibration view, or why not in words the operator can
// act on. A view is kept when the whole board is seen, clear of the image border, not tilted past
// what the microscope's depth of field allows, held still, sharp, and far enough (ROS's L1 distance
// over X, Y, Size, Skew) from every view already kept. A manual capture (force) skips the
// stillness and similarity checks, never the others.
#include <cstddef>
#include <limits>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "calib/board_coverage.h"
#include "calib/board_detection.h"

namespace loupe::calib {

struct CaptureRuleOptions {
  double still_s = 0.8;            // the board must be still this long
  double still_px = 1.0;           // still: mean corner motion between consecutive frames <= this
  double min_distance = 0.2;       // L1 params distance to every kept view must be >= this
  double border_margin_px = 8.0;   // every corner at least this far inside the image
  double max_blur_sigma_px = 2.5;  // the edges' Gaussian sigma (estimate_board_blur) at most this
  double max_tilt_deg = 35.0;      // the board's tilt (estimate_board_tilt_rad) at most this

  void check() const;  // throws loupe::Error naming the bad option
};

// In the order the checks run: the first that fails is the refusal.
enum class CaptureRefusal { kNone, kNoBoard, kPartialBoard, kNearBorder, kTilted, kMoving, kBlurred, kTooSimilar };
std::string to_string(CaptureRefusal refusal);  // "no board", "partial board", ... ("none")

struct CaptureDecision {
  bool capture = false;
  CaptureRefusal refusal = CaptureRefusal::kNone;
  std::string message;  // one line for the operator; for a capture, what was kept
  // What this frame measured; NaN (params: has_params false) where the checks did not get that far.
  bool has_params = false;
  BoardViewParams params;
  double motion_px = std::numeric_limits<double>::quiet_NaN();  // mean corner motion since the previous frame
  double still_for_s = 0;
  double tilt_rad = std::numeric_limits<double>::quiet_NaN();
  double blur_sigma_px = std::numeric_limits<double>::quiet_NaN();
  std::optional<std::size_t> nearest_view;  // 0-based index into kept() (messages count from 1)
  double nearest_distance = std::numeric_limits<double>::quiet_NaN();
};

class CaptureRule {
 public:
  // pattern: the board's inner corners per row x per column (inner_corner_pattern); image_size: the
  // camera's. Throws loupe::Error for bad options or sizes.
  CaptureRule(cv::Size pattern, cv::Size image_size, const CaptureRuleOptions& options = {});

  // One frame: its time (s, non-decreasing), its 8-bit grey image (image_size; for the blur check)
  // and its board detection. A kept frame's params join kept(). Throws loupe::Error for bad input
  // (time going backwards, a wrong image, object and image points of different counts).
  CaptureDecision feed(double time_s, const cv::Mat& grey, const BoardDetection& detection, bool force = false);

  // The wizard's undo and restore: add a view's params, or drop kept()[index] (throws when out of range).
  void keep(const BoardViewParams& params);
  void drop(std::size_t index);
  const std::vector<BoardViewParams>& kept() const { return kept_; }
  const CaptureRuleOptions& options() const { return options_; }

 private:
  cv::Size pattern_, image_size_;
  CaptureRuleOptions options_;
  std::vector<BoardViewParams> kept_;
  std::vector<cv::Point2f> previous_;  // last frame's corners; empty after a frame without the board
  std::optional<double> last_time_s_;
  double still_since_s_ = 0;
};

// The Gaussian blur of the board's edges, from a step edge's profile: an edge of contrast C blurred
// by sigma has a peak gradient C / (sigma sqrt(2 pi)). Measured inside the outside-corner
// quadrilateral: C from the grey levels' 5th and 95th percentiles, the peak gradient as the median
// of the edges' ridge values (gradient maxima across the edge), after a light smoothing that is
// taken out again. Includes the pixels' own blur (about 0.4-0.6 px for a sharp edge).
struct BlurEstimate {
  double sigma_px = std::numeric_limits<double>::infinity();  // +inf: no edges to measure
  double contrast = 0;       // grey levels, white - black
  double peak_gradient = 0;  // grey levels per px
  int ridge_pixels = 0;
};
// Throws loupe::Error for an image that is not 8-bit grey, or a partial corner list.
BlurEstimate estimate_board_blur(const cv::Mat& grey, const std::vector<cv::Point2f>& corners, cv::Size pattern);

// The board's tilt out of the image plane: an affine fit image = A * board (x, y) + t has singular
// values s1 >= s2, and an orthographic view of a plane tilted by theta has s2 / s1 = cos(theta).
// Exact for telecentric (affine) optics and square pixels, close for a pinhole camera far from a
// small board, as on a microscope. Throws loupe::Error for fewer than 3 points, counts that differ,
// board points off z = 0 or all on one line.
double estimate_board_tilt_rad(const std::vector<cv::Point2f>& image_points,
                               const std::vector<cv::Point3f>& object_points);

}  // namespace loupe::calib
