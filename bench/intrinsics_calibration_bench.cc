// Zhang intrinsics on OpenCV's 13 sample chessboard images (opencv-doc, 640 x 480, 9 x 6 inner
// corners): board detection per image with each chessboard detector, the calibration itself
// (calibrateCameraExtended, fixed aspect ratio as the sample's left_intrinsics.yml) and the
// hold-out check (two more calibrations + the model difference over the image), each on one
// OpenCV thread and on all of them.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <regex>
#include <string>
#include <vector>

#include "calib/board_detection.h"
#include "calib/intrinsics_calibration.h"

namespace loupe::calib {
namespace {

namespace fs = std::filesystem;

struct Sample {
  std::vector<cv::Mat> images;
  std::vector<CalibrationView> views;  // classic detections
  cv::Size size;
};

const Sample& sample() {
  static const Sample s = [] {
    Sample out;
    std::vector<fs::path> files;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator("/usr/share/doc/opencv-doc/examples/data", ec)) {
      if (std::regex_match(e.path().filename().string(), std::regex("left[0-9][0-9]\\.jpg"))) files.push_back(e.path());
    }
    std::sort(files.begin(), files.end());
    for (const fs::path& f : files) {
      out.images.push_back(cv::imread(f.string(), cv::IMREAD_GRAYSCALE));
      const BoardDetection d = detect_board(out.images.back(), BoardSpec{});
      if (d.found) out.views.push_back({f.filename().string(), d.object_points, d.image_points});
    }
    if (!out.images.empty()) out.size = out.images.front().size();
    return out;
  }();
  return s;
}

class OpenCvThreads {
 public:
  explicit OpenCvThreads(int n) : saved_(cv::getNumThreads()) { cv::setNumThreads(n); }
  ~OpenCvThreads() { cv::setNumThreads(saved_); }

 private:
  int saved_;
};

IntrinsicsCalibrationOptions sample_options() {
  IntrinsicsCalibrationOptions o;
  o.fix_aspect = true;  // flags 2, as left_intrinsics.yml
  return o;
}

void detect(benchmark::State& state, BoardDetector detector, int threads) {
  const Sample& s = sample();
  if (s.images.size() != 13) {
    state.SkipWithError("opencv-doc sample images not found");
    return;
  }
  BoardSpec spec;
  spec.detector = detector;
  OpenCvThreads t(threads);
  for (auto _ : state) {
    int found = 0;
    for (const cv::Mat& image : s.images) found += detect_board(image, spec).found ? 1 : 0;
    benchmark::DoNotOptimize(found);
    if (found != static_cast<int>(s.images.size())) state.SkipWithError("a sample board was not found");
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(s.images.size()));
  state.counters["images"] = static_cast<double>(s.images.size());
}

void calibrate(benchmark::State& state, int threads) {
  const Sample& s = sample();
  if (s.views.size() != 13) {
    state.SkipWithError("opencv-doc sample images not found");
    return;
  }
  OpenCvThreads t(threads);
  double rms = 0;
  for (auto _ : state) {
    const IntrinsicsCalibration c = calibrate_intrinsics(s.views, s.size, sample_options());
    rms = c.rms_px;  // read after the loop: the calibration cannot be optimised away
  }
  state.counters["rms_px"] = rms;
}

void hold_out(benchmark::State& state, int threads) {
  const Sample& s = sample();
  if (s.views.size() != 13) {
    state.SkipWithError("opencv-doc sample images not found");
    return;
  }
  OpenCvThreads t(threads);
  double max_px = 0;
  for (auto _ : state) {
    const HoldOutCheck h = hold_out_check(s.views, s.size, sample_options());
    max_px = h.max_px;
  }
  state.counters["max_px"] = max_px;
}

BENCHMARK_CAPTURE(detect, classic_13_images_1_thread, BoardDetector::kClassic, 1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(detect, classic_13_images_all_threads, BoardDetector::kClassic, -1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(detect, sb_13_images_1_thread, BoardDetector::kSectorBased, 1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(detect, sb_13_images_all_threads, BoardDetector::kSectorBased, -1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(calibrate, 13_views_1_thread, 1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(calibrate, 13_views_all_threads, -1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(hold_out, 13_views_1_thread, 1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace loupe::calib

BENCHMARK_MAIN();
