#include "hw/simulated_camera.h"

#include <cmath>

#include "core/error.h"
#include "hw/simulated_world.h"

namespace loupe::hw {
namespace {

constexpr double kReferenceExposureUs = 10000.0;

}  // namespace

SimulatedCamera::SimulatedCamera(const std::string& name, const SimulatedWorld& world,
                                 Renderer& renderer, const ImagingOptions& options)
    : name_(name), world_(world), renderer_(renderer), configured_(options) {
  const Camera truth = world_.true_camera(name_);
  sensor_ = {truth.width, truth.height};
  roi_ = {0, 0, truth.width, truth.height};
}

// Built at the first grab: its distortion and vignetting maps cost a good part of a second at
// 5 Mpx, which a bench that only moves stages should not pay.
void SimulatedCamera::rebuild_former() {
  ImagingOptions o = configured_;
  o.exposure *= exposure_us_ / kReferenceExposureUs;
  o.sensor.gain *= std::pow(10.0, gain_db_ / 20.0);
  // Intrinsics never change on the bench; the pose does (focus drives, the eye-in-hand carrier)
  // and is taken from the world at each grab.
  former_ = std::make_unique<ImageFormer>(world_.true_camera(name_), o);
}

Frame SimulatedCamera::grab() {
  if (fault_ && fault_->frames_to_drop > 0) {
    --fault_->frames_to_drop;
    ++fault_->frames_dropped;
    throw Error("camera '" + name_ + "': frame lost (injected fault on the simulated bench)");
  }
  const Scene scene = world_.true_scene();
  const Camera& camera = scene.camera(name_);
  RenderRequest request;
  request.color = configured_.illumination == Illumination::kRingLight;
  request.depth = true;
  request.mask = true;
  request.coverage = true;  // sub-pixel silhouettes (image_formation.h)
  renderer_.render_into(scene, camera, request, rendering_);
  if (!former_) rebuild_former();
  Frame frame;
  frame.frame_id = next_frame_id_++;
  frame.timestamp_s = world_.clock().now_s();
  const cv::Mat full = former_->form(rendering_, frame.frame_id);
  frame.image = roi_ == cv::Rect(0, 0, sensor_.width, sensor_.height) ? full : full(roi_).clone();
  return frame;
}

void SimulatedCamera::set_exposure_us(double exposure_us) {
  if (!(exposure_us > 0) || exposure_us > 1e7) {
    throw Error("camera '" + name_ + "': exposure " + std::to_string(exposure_us) + " us out of (0, 1e7]");
  }
  exposure_us_ = exposure_us;
  former_.reset();
}

void SimulatedCamera::set_gain_db(double gain_db) {
  if (!(gain_db >= 0 && gain_db <= 40)) {
    throw Error("camera '" + name_ + "': gain " + std::to_string(gain_db) + " dB out of [0, 40]");
  }
  gain_db_ = gain_db;
  former_.reset();
}

void SimulatedCamera::set_roi(const cv::Rect& roi) {
  const cv::Rect full(0, 0, sensor_.width, sensor_.height);
  const cv::Rect r = roi.empty() ? full : roi;
  if ((r & full) != r) {
    throw Error("camera '" + name_ + "': ROI " + std::to_string(r.x) + "," + std::to_string(r.y) + " " +
                std::to_string(r.width) + "x" + std::to_string(r.height) + " leaves the " +
                std::to_string(sensor_.width) + "x" + std::to_string(sensor_.height) + " sensor");
  }
  roi_ = r;
}

void SimulatedCamera::set_frame_rate_hz(double hz) {
  if (!(hz > 0 && hz <= 1000)) throw Error("camera '" + name_ + "': frame rate out of (0, 1000] Hz");
  frame_rate_hz_ = hz;
}

std::optional<Camera> SimulatedCamera::nominal_intrinsics() const {
  return world_.nominal_scene().camera(name_);
}

}  // namespace loupe::hw
