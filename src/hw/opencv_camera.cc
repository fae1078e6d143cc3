#include "hw/opencv_camera.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/log.h"

namespace loupe::hw {
namespace {

constexpr double kUnknown = std::numeric_limits<double>::quiet_NaN();

bool all_digits(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c) != 0; });
}

}  // namespace

void OpenCvCameraOptions::check() const {
  if (source.empty()) throw Error("opencv camera options: source is empty");
  if (!(nominal_fps > 0.0) || !std::isfinite(nominal_fps)) {
    throw Error("opencv camera options: nominal_fps must be > 0, got " + std::to_string(nominal_fps));
  }
}

OpenCvCamera::OpenCvCamera(const OpenCvCameraOptions& options) : options_(options) {
  options.check();
  const std::string label = name();
  bool opened = false;
  try {
    if (all_digits(options.source)) {
      kind_ = Kind::kDevice;
      opened = capture_.open(std::stoi(options.source), cv::CAP_ANY);
    } else if (options.source.find('!') != std::string::npos) {
      kind_ = Kind::kPipeline;
      opened = capture_.open(options.source, cv::CAP_GSTREAMER);
    } else {
      kind_ = Kind::kRecording;
      // A pattern names no one file; a plain path that is missing deserves its own message.
      if (options.source.find('%') == std::string::npos && !std::filesystem::exists(options.source)) {
        throw Error(label + ": no such file");
      }
      opened = capture_.open(options.source, cv::CAP_ANY);
    }
  } catch (const cv::Exception& e) {
    throw Error(label + ": cannot open: " + e.what());
  }
  if (!opened || !capture_.isOpened()) throw Error(label + ": cannot open (no backend accepts this source)");
  cv::Mat raw;
  if (!capture_.read(raw) || raw.empty()) throw Error(label + ": opened, but delivered no frame");
  pending_ = convert(raw);
  full_size_ = pending_.size();
  roi_ = cv::Rect({0, 0}, full_size_);
  switch (pending_.type()) {
    case CV_8UC1: format_ = PixelFormat::kMono8; break;
    case CV_16UC1: format_ = PixelFormat::kMono16; break;
    default: format_ = PixelFormat::kBgr8; break;
  }
  if (kind_ == Kind::kRecording) {
    const double fps = capture_.get(cv::CAP_PROP_FPS);
    // A pattern has no rate of its own (FFmpeg's image2 reports a made-up 25).
    const bool pattern = options.source.find('%') != std::string::npos;
    recording_fps_ = (!pattern && fps > 0.0 && std::isfinite(fps)) ? fps : options.nominal_fps;
  }
  opened_at_ = std::chrono::steady_clock::now();
  LOUPE_LOG(kInfo, "opened " << label << " through " << capture_.getBackendName() << ": " << full_size_.width
                             << "x" << full_size_.height << " " << to_string(format_));
}

std::string OpenCvCamera::name() const { return "opencv camera '" + options_.source + "'"; }

cv::Mat OpenCvCamera::convert(const cv::Mat& raw) const {
  cv::Mat out;
  switch (raw.type()) {
    case CV_8UC1:
    case CV_16UC1: out = raw; break;
    case CV_8UC3:
      if (options_.to_mono) cv::cvtColor(raw, out, cv::COLOR_BGR2GRAY);
      else out = raw;
      break;
    case CV_8UC4: cv::cvtColor(raw, out, options_.to_mono ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGRA2BGR); break;
    default:
      throw Error(name() + ": frames of OpenCV type " + std::to_string(raw.type()) +
                  " are not supported (8-bit grey or colour, 16-bit grey)");
  }
  return out;
}

Frame OpenCvCamera::grab() {
  Frame frame;
  cv::Mat image;
  if (!pending_.empty()) {
    image = pending_;
    pending_.release();
  } else {
    cv::Mat raw;
    bool ok = false;
    try {
      ok = capture_.read(raw);
    } catch (const cv::Exception& e) {
      throw Error(name() + ": cannot read frame " + std::to_string(next_id_) + ": " + e.what());
    }
    if (!ok || raw.empty()) {
      throw Error(name() + (kind_ == Kind::kRecording
                                ? ": end of the recording after " + std::to_string(next_id_) + " frames"
                                : ": the device stopped delivering frames after " + std::to_string(next_id_)));
    }
    image = convert(raw);
  }
  if (image.size() != full_size_) {
    throw Error(name() + ": frame " + std::to_string(next_id_) + " is " + std::to_string(image.cols) + "x" +
                std::to_string(image.rows) + ", the first was " + std::to_string(full_size_.width) + "x" +
                std::to_string(full_size_.height));
  }
  frame.frame_id = next_id_++;
  if (kind_ == Kind::kRecording) {
    frame.timestamp_s = static_cast<double>(frame.frame_id) / recording_fps_;
  } else {
    frame.timestamp_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - opened_at_).count();
  }
  // Own the pixels: VideoCapture may reuse its buffer at the next read.
  frame.image = roi_.size() == full_size_ ? image.clone() : image(roi_).clone();
  return frame;
}

void OpenCvCamera::set_exposure_us(double exposure_us) {
  if (kind_ != Kind::kDevice) throw Error(name() + ": only a live device can change its exposure");
  if (capture_.getBackendName() != "V4L2") {
    throw Error(name() + ": exposure in microseconds is known only for V4L2 devices, not " + capture_.getBackendName());
  }
  // V4L2: auto exposure 1 = manual; exposure_absolute counts 100 us.
  if (!capture_.set(cv::CAP_PROP_AUTO_EXPOSURE, 1) || !capture_.set(cv::CAP_PROP_EXPOSURE, exposure_us / 100.0)) {
    throw Error(name() + ": the device refused exposure " + std::to_string(exposure_us) + " us");
  }
}

double OpenCvCamera::exposure_us() const {
  if (kind_ != Kind::kDevice || capture_.getBackendName() != "V4L2") return kUnknown;
  return capture_.get(cv::CAP_PROP_EXPOSURE) * 100.0;
}

void OpenCvCamera::set_gain_db(double gain_db) {
  throw Error(name() + ": VideoCapture has no gain in dB (asked for " + std::to_string(gain_db) + " dB)");
}

double OpenCvCamera::gain_db() const { return kUnknown; }

void OpenCvCamera::set_roi(const cv::Rect& roi) {
  const cv::Rect full({0, 0}, full_size_);
  const cv::Rect r = roi.empty() ? full : roi;
  if ((r & full) != r) {
    throw Error(name() + ": ROI " + std::to_string(r.x) + "," + std::to_string(r.y) + "," + std::to_string(r.width) +
                "," + std::to_string(r.height) + " is outside the " + std::to_string(full_size_.width) + "x" +
                std::to_string(full_size_.height) + " frame");
  }
  roi_ = r;
}

void OpenCvCamera::set_frame_rate_hz(double hz) {
  if (kind_ != Kind::kDevice) throw Error(name() + ": only a live device can change its frame rate");
  if (!(hz > 0.0) || !capture_.set(cv::CAP_PROP_FPS, hz)) {
    throw Error(name() + ": the device refused frame rate " + std::to_string(hz) + " Hz");
  }
}

double OpenCvCamera::frame_rate_hz() const {
  if (kind_ == Kind::kRecording) return recording_fps_;
  const double fps = capture_.get(cv::CAP_PROP_FPS);
  return fps > 0.0 ? fps : kUnknown;
}

}  // namespace loupe::hw
