#pragma once
// Any source OpenCV's VideoCapture opens: a camera index (V4L2 webcams, "0"), a video file, an
// image-file pattern ("frames/img_%04d.png") or a GStreamer pipeline ending in appsink.
// Settings go through VideoCapture properties, which only live devices honour, and the ROI is
// cut out in software (VideoCapture has no sensor ROI).
#include <chrono>
#include <memory>
#include <opencv2/videoio.hpp>
#include <string>

#include "hw/camera_device.h"

namespace loupe::hw {

struct OpenCvCameraOptions {
  // All digits: a device index. Containing a '!': a GStreamer pipeline. Otherwise a video file or
  // an image-file pattern (printf-style %d).
  std::string source;
  // Colour frames are converted to Mono8 (microscope cameras are monochrome).
  bool to_mono = false;
  // The rate that stamps the frames of an image pattern (or a video that declares no rate).
  double nominal_fps = 25.0;

  void check() const;
};

class OpenCvCamera : public CameraDevice {
 public:
  // Opens the source and reads its first frame (which the first grab() returns), so that format and
  // size are known. Throws loupe::Error naming the source when it cannot be opened or is empty.
  explicit OpenCvCamera(const OpenCvCameraOptions& options);

  std::string name() const override;
  // frame_id counts from 0. timestamp_s: a recording's position (frame_id / its frame rate); a live
  // device's time of arrival on the host's steady clock since opening. Throws at the end of a
  // recording and when a live device stops delivering.
  Frame grab() override;

  PixelFormat pixel_format() const override { return format_; }
  cv::Size sensor_size() const override { return full_size_; }

  // Live devices only (a recording cannot be re-exposed). Exposure goes to CAP_PROP_EXPOSURE in
  // V4L2's unit (100 us) with auto exposure off; gain has no dB scale in VideoCapture, so
  // set_gain_db throws for every source. The getters return NaN for what the source cannot tell.
  void set_exposure_us(double exposure_us) override;
  double exposure_us() const override;
  void set_gain_db(double gain_db) override;
  double gain_db() const override;
  // Cut from each frame in software; must lie inside sensor_size().
  void set_roi(const cv::Rect& roi) override;
  cv::Rect roi() const override { return roi_; }
  // Live devices: CAP_PROP_FPS. Recordings: their own rate, which cannot be changed.
  void set_frame_rate_hz(double hz) override;
  double frame_rate_hz() const override;

 private:
  enum class Kind { kDevice, kPipeline, kRecording };
  cv::Mat convert(const cv::Mat& raw) const;

  OpenCvCameraOptions options_;
  Kind kind_ = Kind::kRecording;
  cv::VideoCapture capture_;
  cv::Mat pending_;  // the frame read when opening
  PixelFormat format_ = PixelFormat::kBgr8;
  cv::Size full_size_;
  cv::Rect roi_;
  std::uint64_t next_id_ = 0;
  double recording_fps_ = 0.0;
  std::chrono::steady_clock::time_point opened_at_;
};

}  // namespace loupe::hw
