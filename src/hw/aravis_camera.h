#pragma once
// GenICam cameras (GigE Vision, USB3 Vision, Aravis's in-process fake camera) through Aravis 0.8.
// Frames are acquired continuously into a pool of buffers that the stream thread fills; grab()
// hands back the buffers filled before it was called (frames exposed before a stage settled or a
// setting changed), waits for the next one, copies it into a cv::Mat and hands it back too. So a
// grab never returns a frame older than the call, and a slow consumer drops frames (gaps in
// frame_id) instead of stalling the camera. The next frame's exposure may have begun before the
// call, as on any camera that streams.
// Use one camera from one thread at a time. Aravis's types stay inside the .cc: this header needs
// neither glib nor Aravis.
#include <memory>
#include <string>
#include <vector>

#include "hw/camera_device.h"

namespace loupe::hw {

struct AravisCameraOptions {
  // An Aravis device id ("Basler-21234567", "Aravis-Fake-GV01"), a GigE camera's IP address, or
  // "Fake_1" for Aravis's in-process fake camera (ids starting with "Fake" enable that interface).
  // Empty: the first camera found.
  std::string device_id;
  PixelFormat pixel_format = PixelFormat::kMono8;  // kMono8 or kMono16
  int n_buffers = 8;                               // buffers in the stream's pool
  // grab() throws when no complete frame arrives within this time, so a camera that vanishes
  // mid-stream is an error, never a hang. Keep it above the exposure plus the frame period.
  double timeout_s = 2.0;

  // Throws loupe::Error naming the bad field.
  void check() const;
};

class AravisCamera : public CameraDevice {
 public:
  // Opens the camera and sets continuous acquisition and the pixel format; acquisition starts at
  // the first grab(). Throws loupe::Error naming the device when it cannot be opened or configured.
  explicit AravisCamera(const AravisCameraOptions& options);
  // Stops acquisition. A camera that vanished (lost control, or a grab timed out) is released on a
  // background thread instead: Aravis retries its closing commands for about 8 s.
  ~AravisCamera() override;
  AravisCamera(const AravisCamera&) = delete;
  AravisCamera& operator=(const AravisCamera&) = delete;

  // The ids of the cameras Aravis finds now (GigE discovery, USB); with include_fake, the
  // in-process fake camera too.
  static std::vector<std::string> list_devices(bool include_fake = false);

  std::string name() const override;
  // frame_id: the device's frame (block) id, unwrapped so it keeps increasing across the 16-bit
  // wrap of GigE Vision 1.x; timestamp_s: the buffer's device timestamp (the host's reception time
  // when the device gives none). Incomplete buffers are skipped (a gap in frame_id).
  Frame grab() override;

  PixelFormat pixel_format() const override;
  // Changing the format stops acquisition (the payload size changes); the next grab() restarts it.
  void set_pixel_format(PixelFormat format);
  cv::Size sensor_size() const override;

  void set_exposure_us(double exposure_us) override;
  double exposure_us() const override;
  // The SFNC "Gain" feature, which the standard gives in dB.
  void set_gain_db(double gain_db) override;
  double gain_db() const override;
  // Stops acquisition while the region changes (the payload size changes). The camera's offset and
  // size increments apply: a rect that does not fit them is an error, not silently rounded.
  void set_roi(const cv::Rect& roi) override;
  cv::Rect roi() const override;
  void set_frame_rate_hz(double hz) override;
  double frame_rate_hz() const override;

  // Starts or stops continuous acquisition explicitly (grab() starts it when needed).
  void start_acquisition();
  void stop_acquisition();
  bool acquiring() const;
  // Frames skipped because a buffer arrived incomplete (lost packets, timeouts inside a frame).
  std::uint64_t incomplete_frames() const;
  // Frames filled before a grab() asked for one, handed back unread.
  std::uint64_t dropped_frames() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace loupe::hw
