#pragma once
// Fine relative orientation of paper 000 (§III.B, eqs 9-12), about the component axis (Z_w) from
// the top camera C1. B's lever corners P_r = L_pr x L_br and Q_r = L_qr x L_br (eq 9, computed
// with core/line2d.h intersection(): the printed formula is garbled) come from B's image; A's
// projected region R (Otsu) and groove lines L_ar from A's image, taken after B moved away. The
// corners are first translated by (u_t, v_t) minimising S, the sum of their distances to the
// groove lines (eq 10); then eq (12) says which way to turn: +eps when some P_r lies in R and no
// Q_r does, -eps for the opposite, 0 when none does.
//
// Eq (10) is a sum of absolute distances (L1) while eq (11) zeroes the derivatives of S^2: both
// objectives are offered. kLeastSquares (the default) minimises the sum of squared distances
// (normal equations, 2x2): unique, and on paper 000's parts it centres the corners in the grooves.
// kL1 minimises eq (10) exactly: S is convex and piecewise linear in (u_t, v_t), so a minimum lies
// where two of the six distances vanish; every such pair is solved and the best taken. But on
// these parts the L1 minimum is not unique: the three groove normals sum to zero, so S is flat
// over the whole triangle of translations that keeps every corner on its side of its line (up to
// 2 x the 10 um clearance from the centre), and the vertex found is an arbitrary corner of it;
// that is why least squares is the default.
#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "core/line2d.h"
#include "core/units.h"

namespace loupe::tracking {

struct LeverLines {
  Line2d b;  // L_br: the lever's outer face
  Line2d p;  // L_pr: the side edge through P_r
  Line2d q;  // L_qr: the side edge through Q_r
};

struct LeverCorners {
  Eigen::Vector2d p = Eigen::Vector2d::Zero();  // P_r = L_pr x L_br
  Eigen::Vector2d q = Eigen::Vector2d::Zero();  // Q_r = L_qr x L_br
};

// Eq (9) for each lever; throws loupe::Error naming the lever when two lines are parallel.
std::vector<LeverCorners> lever_corners(const std::vector<LeverLines>& levers);

// Each lever's corners moved along its face, apart or together about their middle, to width_px
// apart: a lever's width as made, where its side edges were found wider or narrower (in C1 the
// side edges of B's levers come out 1-2 px outside each, so the corners stood 2-4 px too far
// apart and fell into A's region R, inside the grooves' 4.3 px of clearance). Throws loupe::Error
// for a width <= 0 or a lever whose corners coincide.
std::vector<LeverCorners> corners_at_width(const std::vector<LeverCorners>& corners, double width_px);

enum class FineObjective { kL1, kLeastSquares };

// (u_t, v_t) minimising S (eq 10) over the corners translated to (u - u_t, v - v_t), the corners
// of lever r measured against groove line r. Throws loupe::Error for mismatched or empty lists,
// or groove lines that do not fix a translation (all parallel).
Eigen::Vector2d corner_translation(const std::vector<LeverCorners>& corners,
                                   const std::vector<Line2d>& groove_lines, FineObjective objective);

// Eq (10) itself: the sum of |distance| of the translated corners to their groove lines (px).
double corner_distance_sum(const std::vector<LeverCorners>& corners, const std::vector<Line2d>& groove_lines,
                           const Eigen::Vector2d& translation);

struct OtsuRegionOptions {
  // R is the brighter class (a ring-lit top face on a dark bore); false takes the darker one.
  bool part_is_bright = true;
  int blur_kernel_px = 5;  // Gaussian pre-blur (odd; 0 or 1 = none) against sensor noise
};

// R (paper 000 §III.B): Otsu's threshold of the 8-bit grey (or BGR) image inside `roi` (empty:
// the whole image). Returns a CV_8UC1 mask of the image's size, 255 in R. Throws loupe::Error for
// an empty image or an roi outside it.
cv::Mat otsu_region(const cv::Mat& image, const cv::Rect& roi = {}, const OtsuRegionOptions& options = {});

struct FineOrientationOptions {
  double epsilon_rad = deg_to_rad(0.03);  // paper: 0.03 deg
  FineObjective objective = FineObjective::kLeastSquares;
  // After the translation the corners sit on the groove lines, i.e. on R's border; each is tested
  // this far inside the groove (towards the corners' centroid, along the line's normal), where the
  // lever's face lies when assembled (the 10 um clearance is 4.3 px at 2.3 um/px).
  double inset_px = 2.0;
  void check() const;  // throws loupe::Error for a negative epsilon or inset
};

struct FineOrientation {
  Eigen::Vector2d translation = Eigen::Vector2d::Zero();  // (u_t, v_t)
  double distance_sum_px = 0.0;                           // S at the minimum
  std::vector<LeverCorners> translated;                   // the tested points (translated, inset)
  std::vector<bool> p_in_region, q_in_region;
  // Eq (12): +eps, 0 or -eps. When P and Q corners both fall in R, eq (12) has no case: 0 with
  // both_in_region set (the caller should stop: the levers would touch whichever way it turns).
  double delta_theta_c1_rad = 0.0;
  bool both_in_region = false;
};

// Eqs (10)-(12). `region` is R as otsu_region() returns it (CV_8UC1, nonzero in R). A point
// outside the image counts as outside R. Throws loupe::Error for bad inputs.
FineOrientation fine_orientation(const std::vector<LeverCorners>& corners, const std::vector<Line2d>& groove_lines,
                                 const cv::Mat& region, const FineOrientationOptions& options = {});

}  // namespace loupe::tracking
