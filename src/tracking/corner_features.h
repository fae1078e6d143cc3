#pragma once
// Corner points as intersections of extracted edge lines (paper 000, eq 9, in its corrected form
// core/line2d.h intersection()): the lever corners P_r = L_pr x L_br and Q_r = L_qr x L_br of
// paper 000, the support block's corners of paper 002, the marker's triangle (marker_detection.h).
//
// A polygon's corners are found from its predicted image vertices (the model projected with the
// predicted pose): each side's line is extracted in a band around the predicted side, its ends
// kept corner_margin_px away from the predicted corners (where the edge bends), with the side's
// predicted line as the expectation (so the right edge is taken, not a parallel neighbour); then
// consecutive sides are intersected. Sub-pixel lines give sub-pixel corners.
#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "tracking/line_extractor.h"

namespace loupe::tracking {

struct Corner {
  Eigen::Vector2d point{0, 0};
  double confidence = 0;  // min of the two lines' confidences x sin of the angle between them
  std::string failure;
  bool ok() const { return failure.empty(); }
};

// The intersection of two extracted lines. Fails (with the reason) when they are within
// min_angle_rad of parallel.
Corner corner_from_lines(const ExtractedLine& l1, const ExtractedLine& l2, double min_angle_rad = 0.1);

struct PolygonCornerOptions {
  double side_band_px = 12.0;      // half-width of the search band around each predicted side
  double corner_margin_px = 6.0;   // side bands stop this far from the predicted corners
  double angle_tolerance_rad = 5.0 * std::numbers::pi / 180.0;  // around each predicted side's angle
  double min_corner_angle_rad = 0.1;
  LineExtractorOptions lines;
  void check() const;  // throws loupe::Error naming the bad field
};

struct PolygonCorners {
  std::vector<Corner> corners;           // one per predicted vertex, in the same order
  std::vector<LineExtraction> sides;     // side i runs from vertex i to vertex i + 1
  bool closed = true;                    // false: an open chain (vertex 0 and the last are ends)
  // The number of corners found; corners[i].failure says why one was not.
  int found() const;
};

// Corners of a polygon (closed: every vertex is the intersection of its two sides) or of an open
// chain (closed = false: only the inner vertices are corners; the end vertices fail). Throws
// loupe::Error for fewer than 3 vertices (2 for an open chain), non-finite vertices, bad options
// or a bad image; a side or corner not found is reported in its failure.
PolygonCorners extract_polygon_corners(const cv::Mat& image, const std::vector<Eigen::Vector2d>& predicted,
                                       bool closed = true, const PolygonCornerOptions& options = {});

}  // namespace loupe::tracking
