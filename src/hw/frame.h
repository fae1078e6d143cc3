#pragma once
// A camera frame as every camera device delivers it.
#include <cstdint>
#include <opencv2/core.hpp>

namespace loupe::hw {

struct Frame {
  cv::Mat image;             // CV_8UC1, CV_16UC1 or CV_8UC3 (BGR)
  double timestamp_s = 0.0;  // device or simulated clock, seconds
  std::uint64_t frame_id = 0;
};

}  // namespace loupe::hw
