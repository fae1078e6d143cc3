#pragma once
// Otsu segmentation of a part's region: paper 000's R (§III.B, eqs 10-12), the set of pixels of
// component A's projection in camera 1's image, against which the lever corners P_r, Q_r of B are
// tested (eq 12: no corner may lie in R once the levers sit in the grooves).
//
// The grey levels of the region of interest are split at Otsu's threshold (the one maximising
// the between-class variance); the part is the dark or the bright class (which one the optics
// give is an expectation from the bench: a back-lit part is dark); small specks are opened away
// and, when a point known to lie on the part is given, only the connected component holding it
// is kept (else the largest). The confidence is Otsu's separability eta = sigma_B^2 / sigma_T^2
// (1 for a two-level image, near 0 for one without two classes).
#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

namespace loupe::tracking {

struct RegionSearch {
  cv::Rect roi;                               // empty: the whole image; else clipped to it
  bool part_is_dark = true;                   // the part is the darker class
  std::optional<Eigen::Vector2d> inside_point;  // a pixel predicted on the part (keeps its component)
};

struct OtsuRegionOptions {
  double blur_sigma_px = 1.0;     // Gaussian blur before thresholding (0: none)
  int open_radius_px = 1;         // morphological opening radius (0: none)
  int min_area_px = 50;           // a smaller region is a failure
  double min_separability = 0.75; // eta below this: no two classes (one Gaussian mode gives 2/pi = 0.64)
  double min_contrast = 10.0;     // class means closer than this (grey levels): no two classes
  void check() const;             // throws loupe::Error naming the bad field
};

struct OtsuRegion {
  cv::Mat mask;              // CV_8U, the image's size: 255 on R, 0 elsewhere (and outside the roi)
  cv::Rect roi;              // the clipped roi
  double threshold = 0;      // Otsu's grey threshold (R is <= it when dark, > it when bright)
  double separability = 0;   // eta, the confidence (0..1)
  int area_px = 0;
  std::string failure;       // why there is no region, when mask is empty
  bool ok() const { return failure.empty(); }
  // Whether the pixel nearest p is in R (false outside the image).
  bool contains(const Eigen::Vector2d& p) const;
};

// Throws loupe::Error for an empty or non-8-bit image, a roi outside it, or bad options.
OtsuRegion segment_otsu_region(const cv::Mat& image, const RegionSearch& search,
                               const OtsuRegionOptions& options = {});

}  // namespace loupe::tracking
