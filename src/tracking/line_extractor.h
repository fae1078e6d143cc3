#pragma once
// Straight edge lines in an image, as paper 000 extracts them (Canny, then the progressive
// probabilistic Hough transform, PPHT), refined to sub-pixel by fitting the edge itself
// (tracking/edge_refinement.h).
//
// The Hough transform is our own PPHT (Matas, Galambos and Kittler's algorithm, as in
// cv::HoughLinesP) over the Canny edge points of the region of interest, with the accumulator
// limited to the angle window expected +- tolerance at a fine angle step (0.05 deg). Why not
// OpenCV's: cv::HoughLinesP searches all 180 deg (3600 angles at 0.05 deg, 18 times the work of a
// +-5 deg window and many more wrong candidates), and cv::HoughLines, which has min_theta /
// max_theta, returns infinite lines without the segments the refinement and the corner features
// need. Without an expected angle the whole half-turn is searched at a coarser step
// (LineExtractorOptions::full_search_angle_step_rad): the refinement, not the accumulator, sets
// the precision.
//
// Returned lines are oriented: like expected_line when it is given; else with angle() within
// 90 deg of the expected angle when that is given; else with angle() in (-pi/2, pi/2].
#include <Eigen/Core>
#include <cstdint>
#include <numbers>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/line2d.h"
#include "tracking/edge_refinement.h"

namespace loupe::tracking {

struct LineSearch {
  cv::Rect roi;                                // empty: the whole image; else clipped to it
  std::optional<double> expected_angle_rad;    // DESIGN.md's line angle atan2(-A, B), modulo pi
  double angle_tolerance_rad = 10.0 * std::numbers::pi / 180.0;  // Hough window: expected +- this
  std::optional<Line2d> expected_line;         // prefer the candidate nearest this line
  double max_offset_px = 50;                   // candidates farther than this from expected_line are dropped
  int max_lines = 8;
};

struct LineExtractorOptions {
  double blur_sigma_px = 1.0;    // Gaussian blur before Canny (0: none); the refinement uses the raw image
  double canny_low = 20.0;       // Canny hysteresis thresholds on the L2 norm of the 3x3 Sobel gradient
  double canny_high = 50.0;
  double hough_angle_step_rad = 0.05 * std::numbers::pi / 180.0;        // in the expected window
  double full_search_angle_step_rad = 0.25 * std::numbers::pi / 180.0;  // no expected angle
  double hough_rho_step_px = 1.0;
  int min_votes = 25;            // accumulator votes for a PPHT line candidate
  double min_length_px = 25.0;   // shorter segments are discarded
  double max_gap_px = 4.0;       // largest gap bridged along a segment
  int max_candidates = 64;       // PPHT stops after this many segments
  std::uint32_t seed = 1;        // the PPHT's random order (fixed: results are repeatable)
  bool refine = true;            // sub-pixel refinement (false: the Hough segments as they are)
  EdgeRefinementOptions refinement;
  // Two candidates closer than this in angle whose segments lie within merge_distance_px of each
  // other's line are one edge (PPHT pieces of one line): merged into one and refined again.
  double merge_angle_rad = 1.0 * std::numbers::pi / 180.0;
  double merge_distance_px = 2.0;
  // Throws loupe::Error naming the first bad field.
  void check() const;
};

struct ExtractedLine {
  Line2d line;                 // normalised, a^2 + b^2 = 1, sub-pixel refined
  Eigen::Vector2d p1, p2;      // segment endpoints on the line (px)
  double confidence = 0;       // 0..1
  double rms_residual_px = 0;  // of the refinement fit
};

struct LineExtraction {
  std::vector<ExtractedLine> lines;   // strongest (or nearest the expectation) first
  std::string failure;                // why nothing was found, when lines is empty
  bool ok() const { return !lines.empty(); }
};

// image: 8-bit grey (or BGR, converted). Never throws for "no line found": returns failure.
// Throws loupe::Error for an empty image or one of another type, a roi outside the image, a
// tolerance outside (0, pi/2), max_lines < 1, max_offset_px <= 0, or invalid options.
LineExtraction extract_lines(const cv::Mat& image, const LineSearch& search,
                             const LineExtractorOptions& options = {});

// 8-bit grey view or conversion of an 8-bit grey, BGR or BGRA image; throws loupe::Error naming
// `who` for anything else. Shared by the feature extractors.
cv::Mat to_grey8(const cv::Mat& image, const std::string& who);

// The line's angle atan2(-A, B) folded into [0, pi) (angles of unoriented lines).
double angle_mod_pi(double angle_rad);
// |a - b| between unoriented line angles, in [0, pi/2].
double angle_difference_mod_pi(double a_rad, double b_rad);

}  // namespace loupe::tracking
