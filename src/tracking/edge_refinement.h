#pragma once
// Sub-pixel refinement of a straight edge by fitting the edge itself: gradient-weighted total
// least squares over the pixels of a band around an initial line (from the Hough transform).
//
// Why this fit: a blurred step edge's gradient across the edge is a symmetric bell centred on the
// edge. The weighted centroid of the pixel centres, each weighted by the gradient component along
// the line's normal (of the edge's polarity), is unbiased for any symmetric profile, and for a
// profile as wide as a Gaussian of sigma >= 1 px the sampling on the pixel grid adds no
// measurable bias (its Fourier terms fall as exp(-2 pi^2 sigma^2)). No interpolation is used, so
// none of its sub-pixel-phase bias enters. The band is cut into stations 1 px long along the
// line; each station's centroid is one edge point, and a weighted total-least-squares line is
// fitted to the edge points, with robust rejection of stations off the line (another edge
// crossing, a corner, a defect). The band is re-centred on the new line and the fit repeated.
//
// Then, optionally (on by default), the edge-profile fit: the band's grey values are fitted by
// Gauss-Newton with the model I = L(t) (1 - Phi(d / s)) + R(t) Phi(d / s), d the distance to the
// line, L and R the grey levels either side (each linear along the line, for shading), s the edge
// width, with Huber weights. This is the maximum-likelihood estimate for Gaussian noise and uses
// every pixel's information at its true weight; the centroid fit above wastes some on the noise of
// the band's flanks (about half the precision in angle at sigma 1.2 px, noise 3 grey levels).
// Any symmetric edge profile leaves the fitted line unbiased, Gaussian or not.
#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>

#include "core/line2d.h"

namespace loupe::tracking {

// The image gradient of a region: gx, gy (CV_32F, same size), pixel (0, 0) of which is pixel
// `origin` of the full image. Sobel 3x3 of the unblurred grey image (see make_gradient_field).
struct GradientField {
  cv::Mat gx, gy;
  cv::Mat grey;  // the grey image over the same region (CV_8U), for the edge-profile fit
  cv::Point origin{0, 0};
};

// Sobel 3x3 gradient of `grey` (CV_8UC1) over `region` (clipped to the image; empty = all).
// Throws loupe::Error for an image that is not 8-bit single-channel or an empty region.
GradientField make_gradient_field(const cv::Mat& grey, const cv::Rect& region = {});

struct EdgeRefinementOptions {
  double half_width_px = 5.0;        // band half-width across the line (|d| <= this)
  double taper_px = 2.0;             // weights fall to 0 (cos^2) over the outer taper_px of the band
  double end_margin_px = 2.0;        // trimmed off each end of the segment (corners, line ends)
  int iterations = 3;                // re-centre the band and refit this many times
  double outlier_threshold = 3.0;    // reject stations beyond this many robust sigmas ...
  double min_outlier_px = 0.3;       // ... but never closer than this to the line
  double min_station_weight = 0.25;  // a station is supported when its weight >= this x median
  int min_stations = 5;              // fewer supported stations: refinement fails
  bool profile_fit = true;           // finish with the edge-profile fit (needs GradientField::grey)
  int profile_iterations = 10;       // Gauss-Newton iterations at most
  double profile_huber = 2.0;        // Huber threshold, in robust sigmas of the grey residuals
  double profile_max_shift_px = 1.5; // a profile fit moving the line further than this is rejected
  // Throws loupe::Error naming the first bad field.
  void check() const;
};

struct EdgeRefinement {
  Line2d line;                 // refined, normalised; oriented like the initial line
  Eigen::Vector2d p1, p2;      // the initial segment's ends projected on the refined line
  double rms_residual_px = 0;  // weighted RMS distance of the inlier edge points to the line
  double coverage = 0;         // inlier stations / stations along the segment (0..1)
  double mean_gradient = 0;    // mean weight per inlier station (gradient units x px)
  double total_weight = 0;     // sum of the inlier stations' weights (edge strength)
  int polarity = 0;            // +1: brighter on the side normal() points to, -1: darker
  int stations = 0;            // inlier stations used by the last fit
  bool profile_fitted = false; // the edge-profile fit gave the line (else the centroid fit did)
  double edge_width_px = 0;    // the profile fit's s (Gaussian sigma of the edge), when fitted
  double contrast = 0;         // |R - L| of the profile fit at the segment's middle, when fitted
  double grey_noise = 0;       // robust sigma of the profile fit's grey residuals, when fitted
  std::string failure;         // why refinement failed (then the other fields are not valid)
  bool ok() const { return failure.empty(); }
};

// Refines the segment p1-p2 on `initial` (image pixels). Never throws for a weak or missing edge:
// returns failure. Throws loupe::Error for invalid options.
EdgeRefinement refine_edge_line(const GradientField& gradient, const Line2d& initial,
                                const Eigen::Vector2d& p1, const Eigen::Vector2d& p2,
                                const EdgeRefinementOptions& options = {});

}  // namespace loupe::tracking
