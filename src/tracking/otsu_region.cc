#include "tracking/otsu_region.h"

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "tracking/line_extractor.h"

namespace loupe::tracking {

void OtsuRegionOptions::check() const {
  const std::string who = "otsu region options: ";
  if (!(blur_sigma_px >= 0.0 && blur_sigma_px <= 20.0)) throw Error(who + "blur_sigma_px must be in [0, 20]");
  if (open_radius_px < 0 || open_radius_px > 20) throw Error(who + "open_radius_px must be in [0, 20]");
  if (min_area_px < 1) throw Error(who + "min_area_px must be >= 1");
  if (!(min_separability >= 0.0 && min_separability < 1.0)) throw Error(who + "min_separability must be in [0, 1)");
  if (!(min_contrast >= 0.0)) throw Error(who + "min_contrast must be >= 0");
}

bool OtsuRegion::contains(const Eigen::Vector2d& p) const {
  if (mask.empty() || !p.allFinite()) return false;
  const long x = std::lround(p.x()), y = std::lround(p.y());
  if (x < 0 || y < 0 || x >= mask.cols || y >= mask.rows) return false;
  return mask.at<std::uint8_t>(static_cast<int>(y), static_cast<int>(x)) != 0;
}

OtsuRegion segment_otsu_region(const cv::Mat& image, const RegionSearch& search,
                               const OtsuRegionOptions& options) {
  const std::string who = "otsu region";
  options.check();
  const cv::Mat grey = to_grey8(image, who);
  const cv::Rect all(0, 0, grey.cols, grey.rows);
  const cv::Rect roi = search.roi.empty() ? all : (search.roi & all);
  if (roi.empty()) throw Error(who + ": the roi lies outside the " + std::to_string(grey.cols) + " x " +
                               std::to_string(grey.rows) + " image");
  OtsuRegion out;
  out.roi = roi;
  cv::Mat view = grey(roi).clone();
  if (options.blur_sigma_px > 0.0) {
    cv::GaussianBlur(view, view, cv::Size(), options.blur_sigma_px, options.blur_sigma_px, cv::BORDER_REPLICATE);
  }
  // Otsu's threshold and separability from the histogram.
  int hist[256] = {0};
  for (int y = 0; y < view.rows; ++y) {
    const std::uint8_t* row = view.ptr<std::uint8_t>(y);
    for (int x = 0; x < view.cols; ++x) ++hist[row[x]];
  }
  const double n = static_cast<double>(view.total());
  double mean = 0.0, var = 0.0;
  for (int g = 0; g < 256; ++g) mean += g * hist[g];
  mean /= n;
  for (int g = 0; g < 256; ++g) var += (g - mean) * (g - mean) * hist[g];
  var /= n;
  double best = -1.0, w0 = 0.0, sum0 = 0.0, contrast = 0.0;
  int threshold = 0;
  for (int t = 0; t < 255; ++t) {
    w0 += hist[t];
    sum0 += t * hist[t];
    if (w0 == 0.0 || w0 == n) continue;
    const double m0 = sum0 / w0, m1 = (mean * n - sum0) / (n - w0);
    const double between = (w0 / n) * (1.0 - w0 / n) * (m0 - m1) * (m0 - m1);
    if (between > best) best = between, threshold = t, contrast = std::abs(m1 - m0);
  }
  out.threshold = threshold;
  out.separability = var > 0.0 && best > 0.0 ? best / var : 0.0;
  if (out.separability < options.min_separability || contrast < options.min_contrast) {
    out.failure = "no two grey classes in the roi (Otsu separability " + std::to_string(out.separability) +
                  ", class means " + std::to_string(contrast) + " grey levels apart; need >= " +
                  std::to_string(options.min_separability) + " and " + std::to_string(options.min_contrast) + ")";
    return out;
  }

  cv::Mat part;
  cv::threshold(view, part, threshold, 255, search.part_is_dark ? cv::THRESH_BINARY_INV : cv::THRESH_BINARY);
  if (options.open_radius_px > 0) {
    const int k = 2 * options.open_radius_px + 1;
    cv::morphologyEx(part, part, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_ELLIPSE, {k, k}));
  }
  cv::Mat labels, stats, centroids;
  const int n_labels = cv::connectedComponentsWithStats(part, labels, stats, centroids, 8, CV_32S);
  int keep = -1;
  if (search.inside_point) {
    const long x = std::lround(search.inside_point->x()) - roi.x, y = std::lround(search.inside_point->y()) - roi.y;
    if (x < 0 || y < 0 || x >= roi.width || y >= roi.height) {
      throw Error(who + ": the inside point lies outside the roi");
    }
    keep = labels.at<int>(static_cast<int>(y), static_cast<int>(x));
    if (keep == 0) {
      out.failure = "the predicted inside point (" + std::to_string(search.inside_point->x()) + ", " +
                    std::to_string(search.inside_point->y()) + ") is not on the " +
                    (search.part_is_dark ? "dark" : "bright") + " class";
      return out;
    }
  } else {
    int best_area = 0;
    for (int l = 1; l < n_labels; ++l) {
      if (stats.at<int>(l, cv::CC_STAT_AREA) > best_area) best_area = stats.at<int>(l, cv::CC_STAT_AREA), keep = l;
    }
  }
  if (keep < 1 || stats.at<int>(keep, cv::CC_STAT_AREA) < options.min_area_px) {
    out.failure = "no region of at least " + std::to_string(options.min_area_px) + " px";
    return out;
  }
  out.area_px = stats.at<int>(keep, cv::CC_STAT_AREA);
  out.mask = cv::Mat::zeros(grey.size(), CV_8U);
  cv::Mat sub = out.mask(roi);
  sub.setTo(255, labels == keep);
  return out;
}

}  // namespace loupe::tracking
