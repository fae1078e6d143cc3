#pragma once
// A camera of the simulated bench: grab() renders the true world through the camera's true
// intrinsics and pose at the current simulated time, then forms a microscope image from it
// (hw/image_formation.h). Its nominal_intrinsics() are what the bench config claims.
#include <memory>

#include "hw/camera_device.h"
#include "hw/image_formation.h"
#include "hw/simulated_faults.h"
#include "render/renderer.h"

namespace loupe::hw {

class SimulatedWorld;

class SimulatedCamera : public CameraDevice {
 public:
  // `world` and `renderer` must outlive the camera.
  SimulatedCamera(const std::string& name, const SimulatedWorld& world, Renderer& renderer,
                  const ImagingOptions& options);

  std::string name() const override { return name_; }
  Frame grab() override;
  PixelFormat pixel_format() const override { return PixelFormat::kMono8; }
  cv::Size sensor_size() const override { return sensor_; }

  // Exposure and gain scale the image formation's exposure and analog gain from their
  // configured values, which correspond to 10 ms and 0 dB.
  void set_exposure_us(double exposure_us) override;
  double exposure_us() const override { return exposure_us_; }
  void set_gain_db(double gain_db) override;
  double gain_db() const override { return gain_db_; }
  void set_roi(const cv::Rect& roi) override;
  cv::Rect roi() const override { return roi_; }
  // Stored only: on the simulated bench the clock is stepped by the procedure, not by frames.
  void set_frame_rate_hz(double hz) override;
  double frame_rate_hz() const override { return frame_rate_hz_; }
  std::optional<Camera> nominal_intrinsics() const override;

  // Fault injection (hw/simulated_faults.h): while the hook has frames to drop, grab() throws
  // loupe::Error "frame lost" and counts the frame as dropped. Null: none.
  void set_fault_hook(std::shared_ptr<CameraFaultHook> hook) { fault_ = std::move(hook); }

  // The intrinsics changed (zoom): the image formation is rebuilt at the next grab.
  void optics_changed() { former_.reset(); }

  // The ideal rendering behind the last frame (for tests and the truth record).
  const RenderResult& last_rendering() const { return rendering_; }

 private:
  void rebuild_former();

  std::string name_;
  const SimulatedWorld& world_;
  Renderer& renderer_;
  ImagingOptions configured_;
  std::unique_ptr<ImageFormer> former_;
  RenderResult rendering_;
  cv::Size sensor_;
  cv::Rect roi_;
  double exposure_us_ = 10000.0;
  double gain_db_ = 0.0;
  double frame_rate_hz_ = 10.0;
  std::uint64_t next_frame_id_ = 0;
  std::shared_ptr<CameraFaultHook> fault_;
};

}  // namespace loupe::hw
