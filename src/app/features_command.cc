// `loupe features lines`: straight edge lines of an image (tracking/line_extractor.h: Canny, the
// angle-windowed probabilistic Hough transform, sub-pixel edge fit), written as JSON, strongest
// (or nearest the expectation) first.
#include <cmath>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <numbers>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <sstream>

#include "app/commands.h"
#include "core/error.h"
#include "core/json_reader.h"
#include "core/log.h"
#include "tracking/line_extractor.h"

namespace loupe::app {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// "x,y,w,h" (integers, w and h > 0).
cv::Rect parse_roi(const std::string& text) {
  std::istringstream in(text);
  int v[4];
  char sep = 0;
  for (int i = 0; i < 4; ++i) {
    if (!(in >> v[i])) throw Error("--roi '" + text + "': expected x,y,w,h (four integers)");
    if (i < 3 && (!(in >> sep) || sep != ',')) throw Error("--roi '" + text + "': expected x,y,w,h (four integers)");
  }
  std::string rest;
  if (in >> rest) throw Error("--roi '" + text + "': unexpected '" + rest + "' after x,y,w,h");
  if (v[2] <= 0 || v[3] <= 0) throw Error("--roi '" + text + "': width and height must be > 0");
  return {v[0], v[1], v[2], v[3]};
}

struct LinesArgs {
  std::string image, roi, out;
  std::optional<double> expect_angle_deg;
  double tolerance_deg = 10.0;
  int max_lines = 8;
  double canny_low = -1.0, canny_high = -1.0;
};

void run_lines(const LinesArgs& a) {
  const cv::Mat image = cv::imread(a.image, cv::IMREAD_GRAYSCALE);
  if (image.empty()) throw Error("--image " + a.image + ": cannot read the image (missing or not an image)");
  tracking::LineSearch search;
  if (!a.roi.empty()) {
    search.roi = parse_roi(a.roi);
    const cv::Rect all(0, 0, image.cols, image.rows);
    if ((search.roi & all).empty()) {
      throw Error("--roi " + a.roi + ": lies outside the " + std::to_string(image.cols) + " x " +
                  std::to_string(image.rows) + " image " + a.image);
    }
  }
  if (a.expect_angle_deg) search.expected_angle_rad = *a.expect_angle_deg * kDeg;
  if (!(a.tolerance_deg > 0.0 && a.tolerance_deg < 90.0)) throw Error("--tolerance-deg: must be in (0, 90)");
  search.angle_tolerance_rad = a.tolerance_deg * kDeg;
  if (a.max_lines < 1) throw Error("--max-lines: must be >= 1");
  search.max_lines = a.max_lines;
  tracking::LineExtractorOptions options;
  if (a.canny_low >= 0.0) options.canny_low = a.canny_low;
  if (a.canny_high >= 0.0) options.canny_high = a.canny_high;

  const tracking::LineExtraction result = tracking::extract_lines(image, search, options);
  nlohmann::json j;
  j["image"] = a.image;
  j["lines"] = nlohmann::json::array();
  for (const auto& l : result.lines) {
    j["lines"].push_back({{"A", l.line.a},
                          {"B", l.line.b},
                          {"C", l.line.c},
                          {"angle_deg", l.line.angle() / kDeg},
                          {"p1", {l.p1.x(), l.p1.y()}},
                          {"p2", {l.p2.x(), l.p2.y()}},
                          {"confidence", l.confidence},
                          {"rms_residual_px", l.rms_residual_px}});
  }
  if (!result.ok()) j["failure"] = result.failure;
  write_file_atomically(a.out, j.dump(2) + "\n");
  if (!result.ok()) throw Error("features lines: " + a.image + ": " + result.failure);
  LOUPE_LOG(kInfo, std::to_string(result.lines.size()) + " line(s) written to " + a.out);
}

}  // namespace

void add_features_command(CLI::App& app) {
  CLI::App& group = command_group(app, "features", "Image features");
  auto args = std::make_shared<LinesArgs>();
  CLI::App* cmd = group.add_subcommand("lines", "Straight edge lines (Canny, Hough, sub-pixel edge fit) as JSON");
  cmd->add_option("--image", args->image, "Image file (read as 8-bit grey)")->required();
  cmd->add_option("--roi", args->roi, "Region of interest x,y,w,h in pixels (default: the whole image)");
  cmd->add_option("--expect-angle-deg", args->expect_angle_deg,
                  "Expected line angle atan2(-A, B) in degrees (modulo 180); limits the Hough search");
  cmd->add_option("--tolerance-deg", args->tolerance_deg, "Search +- this around the expected angle (default 10)");
  cmd->add_option("--max-lines", args->max_lines, "At most this many lines (default 8)");
  cmd->add_option("--canny-low", args->canny_low, "Canny low threshold (default 20)");
  cmd->add_option("--canny-high", args->canny_high, "Canny high threshold (default 50)");
  cmd->add_option("--out", args->out, "Output JSON: {\"lines\": [{A, B, C, p1, p2, confidence}, ...]}")->required();
  cmd->callback([args] { run_lines(*args); });
}

}  // namespace loupe::app
