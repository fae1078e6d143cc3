#pragma once
// A long straight edge near a predicted one, from grey-level profiles across the prediction.
//
// At stations every few pixels along the predicted segment, the steepest grey-level change across
// it within +-max_offset_px (on an image smoothed beforehand, CV_32F); the stations that agree with
// the median offset (the others see an occluder's edge) are fitted with a line, twice, keeping the
// stations within 1 px. Long, faint and partly hidden edges (paper 002's block, out of focus, its
// 7-11 grey-level steps spread over 20-30 px) come out whole, where a Hough segment gives a piece.
#include <Eigen/Core>
#include <array>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

namespace loupe::tracking {

// `smooth`: CV_32FC1. The change across is measured over 2 * half_baseline_px (1: neighbours;
// wider for edges spread over tens of px, smoothed as widely). Returns the segment found (its
// endpoints on the fitted line, at the first and last station that agreed), or nothing with the
// reason in `why` (too few stations see a step of at least min_step grey levels over that
// baseline, or they disagree).
std::optional<std::array<Eigen::Vector2d, 2>> search_profile_edge(const cv::Mat& smooth, const Eigen::Vector2d& p,
                                                                  const Eigen::Vector2d& q, double max_offset_px,
                                                                  double min_step, std::string& why,
                                                                  int half_baseline_px = 1);

// The grey image as search_profile_edge wants it: CV_32F, Gaussian-smoothed by blur_px (0: none).
// Throws loupe::Error for an image that is not single-channel.
cv::Mat smoothed_for_edge_search(const cv::Mat& grey, double blur_px);

}  // namespace loupe::tracking
