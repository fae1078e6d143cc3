#include "calib/file_storage_reading.h"

#include <cctype>
#include <opencv2/core.hpp>
#include <stdexcept>
#include <string>

namespace loupe::calib {

std::string file_storage_error_reason(const std::exception& e) {
  if (const auto* cv_error = dynamic_cast<const cv::Exception*>(&e)) {
    return cv_error->err + (cv_error->func.empty() ? std::string() : " in " + cv_error->func);
  }
  return e.what();
}

void check_single_yaml_document(const std::string& text) {
  std::size_t begin = 0;
  int number = 0;
  bool marker_seen = false, content_seen = false;
  const auto refuse = [&](const std::string& why) {
    throw std::runtime_error("line " + std::to_string(number) + ": " + why +
                             " (loupe reads one YAML document of keys, as OpenCV's FileStorage writes it)");
  };
  while (begin < text.size()) {
    std::size_t end = text.find('\n', begin);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(begin, end - begin);
    begin = end + 1;
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    for (const char c : line) {
      const auto u = static_cast<unsigned char>(c);
      if ((u < 0x20 && c != '\t') || u == 0x7f) refuse("a control character");
    }
    const std::size_t first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;  // blank, or a comment
    if (line[0] == '%') {
      if (content_seen || marker_seen) refuse("a directive after the document began");
      continue;
    }
    if (line.compare(0, 3, "---") == 0) {
      if (marker_seen || content_seen) refuse("a second document");
      const std::size_t rest = line.find_first_not_of(" \t", 3);
      if (rest != std::string::npos && line[rest] != '#') refuse("content on the document marker's line");
      marker_seen = true;
      continue;
    }
    if (line.compare(0, 3, "...") == 0) refuse("a document end marker");
    if (!content_seen) {
      const auto c = static_cast<unsigned char>(line[0]);
      if (!(std::isalnum(c) || c == '_')) refuse("expected keys (key: value) at the top level, from column 0");
      content_seen = true;
    }
  }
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
