#include "tracking/marker_detection.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace loupe::tracking {

void MarkerDetectionOptions::check() const {
  if (!(min_contrast >= 0.0)) throw Error("marker detection options: min_contrast must be >= 0");
  corners.check();
}

MarkerDetection detect_triangle_marker(const cv::Mat& image, const MarkerSearch& search,
                                       const MarkerDetectionOptions& options) {
  options.check();
  const cv::Mat grey = to_grey8(image, "triangle marker");
  MarkerDetection out;
  const std::vector<Eigen::Vector2d> predicted(search.predicted.begin(), search.predicted.end());
  const Eigen::Vector2d centre = (predicted[0] + predicted[1] + predicted[2]) / 3.0;
  const double area2 = std::abs((predicted[1] - predicted[0]).x() * (predicted[2] - predicted[0]).y() -
                                (predicted[1] - predicted[0]).y() * (predicted[2] - predicted[0]).x());
  if (!(area2 > 1.0)) throw Error("triangle marker: the predicted corners are (nearly) collinear");
  out.corners = extract_polygon_corners(grey, predicted, true, options.corners);

  // Contrast across each found side: grey a few pixels inside minus outside, along the side.
  double inside = 0.0, outside = 0.0;
  int samples = 0;
  for (const LineExtraction& side : out.corners.sides) {
    if (!side.ok()) continue;
    const ExtractedLine& l = side.lines[0];
    Eigen::Vector2d n = l.line.normal();
    if (l.line.signed_distance(centre) < 0.0) n = -n;  // towards the inside
    for (int k = 1; k < 20; ++k) {
      const Eigen::Vector2d p = l.p1 + (k / 20.0) * (l.p2 - l.p1);
      const Eigen::Vector2d pi = p + 4.0 * n, po = p - 4.0 * n;
      const long xi = std::lround(pi.x()), yi = std::lround(pi.y()), xo = std::lround(po.x()), yo = std::lround(po.y());
      if (xi < 0 || yi < 0 || xo < 0 || yo < 0 || xi >= grey.cols || xo >= grey.cols || yi >= grey.rows ||
          yo >= grey.rows) {
        continue;
      }
      inside += grey.at<std::uint8_t>(static_cast<int>(yi), static_cast<int>(xi));
      outside += grey.at<std::uint8_t>(static_cast<int>(yo), static_cast<int>(xo));
      ++samples;
    }
  }
  out.contrast = samples > 0 ? (inside - outside) / samples : 0.0;
  const double signed_contrast = options.plate_is_bright ? out.contrast : -out.contrast;

  double confidence = 1.0;
  for (std::size_t i = 0; i < 3; ++i) {
    const Corner& c = out.corners.corners[i];
    if (!c.ok()) {
      out.failure = "T" + std::to_string(i + 1) + ": " + c.failure;
      return out;
    }
    out.t[i] = c.point;
    confidence = std::min(confidence, c.confidence);
  }
  if (signed_contrast < options.min_contrast) {
    out.failure = "the plate is not " + std::string(options.plate_is_bright ? "brighter" : "darker") +
                  " than its surroundings (contrast " + std::to_string(out.contrast) + " grey levels)";
    return out;
  }
  out.confidence = confidence;
  return out;
}

}  // namespace loupe::tracking
