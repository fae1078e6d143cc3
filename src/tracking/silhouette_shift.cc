#include "tracking/silhouette_shift.h"

#include <algorithm>
#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace loupe::tracking {

void SilhouetteShiftOptions::check() const {
  if (max_shift_px < 1) throw Error("silhouette shift: max_shift_px must be >= 1");
  if (!(reduce > 0 && reduce <= 1)) throw Error("silhouette shift: reduce must be in (0, 1]");
  if (!(min_score >= 0 && min_score < 1)) throw Error("silhouette shift: min_score must be in [0, 1)");
}

std::optional<SilhouetteShift> find_silhouette_shift(const cv::Mat& image, const cv::Mat& model_edges,
                                                     const SilhouetteShiftOptions& o) {
  o.check();
  if (image.type() != CV_8UC1 || model_edges.type() != CV_8UC1 || image.size() != model_edges.size()) {
    throw Error("silhouette shift: expected an 8-bit grey image and an 8-bit edge mask of the same size");
  }
  const cv::Size small(std::max(8, int(image.cols * o.reduce)), std::max(8, int(image.rows * o.reduce)));
  cv::Mat img, edges_model;
  cv::resize(image, img, small, 0, 0, cv::INTER_AREA);
  cv::resize(model_edges, edges_model, small, 0, 0, cv::INTER_AREA);
  // The image's edges: Canny on the reduced frame, thresholds from its median.
  cv::Mat blurred, edges_image;
  cv::GaussianBlur(img, blurred, cv::Size(5, 5), 1.2);
  std::vector<uchar> v(blurred.begin<uchar>(), blurred.end<uchar>());
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  const double med = std::max<double>(v[v.size() / 2], 10.0);
  cv::Canny(blurred, edges_image, 0.33 * med, 0.66 * med + 20);
  cv::threshold(edges_model, edges_model, 0, 255, cv::THRESH_BINARY);
  // The model's edges within their bounding box are the template.
  std::vector<cv::Point> nz;
  cv::findNonZero(edges_model, nz);
  if (nz.size() < 10) return std::nullopt;
  const cv::Rect box = cv::boundingRect(nz) & cv::Rect(0, 0, small.width, small.height);
  const int m = std::max(1, int(o.max_shift_px * o.reduce));
  cv::Mat padded;
  cv::copyMakeBorder(edges_image, padded, m, m, m, m, cv::BORDER_CONSTANT, 0);
  const cv::Rect search(box.x, box.y, box.width + 2 * m, box.height + 2 * m);  // in padded coordinates
  cv::Mat a, b;
  cv::GaussianBlur(edges_model(box), a, cv::Size(5, 5), 1.0);
  cv::GaussianBlur(padded(search), b, cv::Size(5, 5), 1.0);
  a.convertTo(a, CV_32F);
  b.convertTo(b, CV_32F);
  cv::Mat score;
  cv::matchTemplate(b, a, score, cv::TM_CCORR_NORMED);
  double best = 0;
  cv::Point at;
  cv::minMaxLoc(score, nullptr, &best, nullptr, &at);
  if (best < o.min_score) return std::nullopt;
  SilhouetteShift s;
  s.shift_px = Eigen::Vector2d(at.x - m, at.y - m) / o.reduce;
  s.score = best;
  return s;
}

}  // namespace loupe::tracking
