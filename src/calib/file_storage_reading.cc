#include "calib/file_storage_reading.h"

#include <cctype>
#include <opencv2/core.hpp>
#include <stdexcept>

namespace loupe::calib {

std::string file_storage_error_reason(const std::exception& e) {
  if (const auto* cv_error = dynamic_cast<const cv::Exception*>(&e)) {
    return cv_error->err + (cv_error->func.empty() ? std::string() : " in " + cv_error->func);
  }
  return e.what();
}

cv::Mat read_opencv_matrix(const cv::FileNode& node) {
  if (!node.isMap()) throw std::runtime_error("expected an !!opencv-matrix (rows, cols, dt, data)");
  const cv::FileNode rows = node["rows"], cols = node["cols"], data = node["data"];
  if (!rows.isInt() || !cols.isInt()) throw std::runtime_error("rows and cols must be integers");
  const long long r = static_cast<int>(rows), c = static_cast<int>(cols);
  if (r <= 0 || c <= 0) throw std::runtime_error("rows and cols must be positive");
  // dt is the element type, with the channel count in front when there are several ("3d").
  const std::string dt = node["dt"].isString() ? static_cast<std::string>(node["dt"]) : "";
  long long channels = 0;
  std::size_t digits = 0;
  while (digits < dt.size() && digits < 2 && std::isdigit(static_cast<unsigned char>(dt[digits]))) {
    channels = channels * 10 + (dt[digits++] - '0');
  }
  if (digits == 0) channels = 1;
  const long long values = data.isSeq() ? static_cast<long long>(data.size()) : 0;
  if (channels < 1 || r * c * channels != values) {
    throw std::runtime_error(std::to_string(r) + "x" + std::to_string(c) + " matrix (dt " + dt + ") with " +
                             std::to_string(values) + " values in data");
  }
  cv::Mat m;
  try {
    node >> m;
  } catch (const cv::Exception& e) {
    throw std::runtime_error("unreadable matrix: " + file_storage_error_reason(e));
  }
  return m;
}

}  // namespace loupe::calib
