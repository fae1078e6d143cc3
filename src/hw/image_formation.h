#pragma once
// Image formation of the simulated bench: a full-resolution rendering -> the 8-bit mono frame a
// microscope camera delivers. In order: illumination (back light or ring light) gives a grey
// radiance image; depth-of-field blur about the focal plane (hw/defocus_blur.h); the camera's lens
// distortion (pinhole cameras, render/distortion_warp.h); cos^4 vignetting; exposure to electrons;
// shot and read noise, gain, quantisation and clipping (hw/sensor_noise.h).
//
// Radiances are relative: 1 is the back light's bright field, or a white surface under the ring
// light. The blur is computed from the thin lens (pinhole cameras: focal length from fx, the pixel
// pitch and the focus distance; aperture from the f-number) or, for telecentric microscope optics,
// from the object-side numerical aperture: blur diameter = 2 NA |z - z_focus|, in pixels.
//
// JSON (e.g. a camera's "imaging" object of a bench file); every key optional, unknown keys are
// errors, errors name the key:
//   { "illumination": "back_light" | "ring_light", "back_light_level": 1, "silhouette_level": 0.03,
//     "ring_light_gain": 1, "background_level": 0.06, "ring_light_falloff": true,
//     "ring_light_distance_mm": 45, "focus_distance_mm": 40, "defocus": true,
//     "defocus_same_surface_levels": -1, "f_number": 8, "numerical_aperture": 0.03, "pixel_pitch_um": 3.45, "diffraction": true,
//     "wavelength_nm": 550, "vignetting": 0.25, "exposure": 0.75, "full_well_e": 15000,
//     "read_noise_e": 10, "gain": 1, "black_level_dn": 0, "shot_noise": true, "read_noise": true,
//     "lens_distortion": true, "seed": 0 }
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "core/camera.h"
#include "hw/defocus_blur.h"
#include "hw/sensor_noise.h"

namespace loupe {
class JsonNode;
class DistortionWarp;
struct RenderResult;
}  // namespace loupe

namespace loupe::hw {

struct BenchConfig;

enum class Illumination {
  kBackLight,  // diffuse light behind the parts: a bright field, parts as dark silhouettes
  kRingLight,  // light around the objective: parts shaded as rendered, a dark stage behind
};

struct ImagingOptions {
  Illumination illumination = Illumination::kRingLight;
  double back_light_level = 1.0;    // back light: radiance of the bright field
  double silhouette_level = 0.03;   // back light: parts are opaque; stray front light is left
  double ring_light_gain = 1.0;     // ring light: radiance = gain * grey(rendered colour) / 255
  double background_level = 0.06;   // ring light: radiance where no part is
  // The ring light is a near source: irradiance falls with the inverse square of its distance, so
  // a face 4.5 mm below the focal plane of a 45 mm working distance gets 17 % less light. This
  // distance is the light's from the focal plane (mm); unset: the focus distance (the light sits at
  // the objective, or at a pinhole camera's centre). Faces in the focal plane keep the gain above.
  bool ring_light_falloff = true;
  std::optional<double> ring_light_distance_mm;

  // Along the camera's z axis (mm). Unset: autofocus on the median depth of the parts in view
  // (ring light) or of their outlines (back light).
  std::optional<double> focus_distance_mm;
  bool defocus = true;  // "defocus_same_surface_levels" sets blur.same_surface_levels
  double f_number = 8.0;             // pinhole cameras: working f-number of the lens
  double numerical_aperture = 0.03;  // telecentric cameras: object side (zoom microscope, 1.5x)
  double pixel_pitch_um = 3.45;      // sensor pixels (Sony ICX625: 2448 x 2050, 3.45 um)
  bool diffraction = true;           // in-focus PSF: Gaussian fit of the Airy disc
  double wavelength_nm = 550.0;

  double vignetting = 0.25;  // fall-off at the farthest image corner (0: none), cos^4 law
  double exposure = 0.75;    // fraction of the full well that a radiance of 1 fills
  SensorOptions sensor;
  bool lens_distortion = true;  // apply the camera's distortion coefficients (pinhole)
  std::uint64_t seed = 0;
  DefocusBlurOptions blur;  // its in_focus_sigma_px is set from the optics (diffraction)

  // Throws loupe::Error naming the key ("f_number: must be > 0, got -1").
  void check() const;
};

// Every key optional (defaults above); errors name the file and key path.
ImagingOptions imaging_options_from_json(const JsonNode& node);
// A bench camera's "imaging" object of its bench file (the defaults where it has none).
ImagingOptions imaging_options_for(const BenchConfig& config, const std::string& camera);

// What the optics give a camera under `options`: per-depth CoC and the in-focus PSF.
struct DefocusModel {
  bool telecentric = false;
  double focus_mm = 0.0;
  double coc_per_mm = 0.0;        // telecentric: CoC diameter (px) per mm of defocus
  double aperture_times_f = 0.0;  // pinhole: (lens aperture diameter mm) * fx, CoC = that * |1/zf - 1/z|
  double in_focus_sigma_px = 0.0;
  // Signed CoC diameter (px) at camera depth z: positive behind the focal plane.
  double signed_coc_px(double z_mm) const;
};
DefocusModel defocus_model(const Camera& camera, const ImagingOptions& options, double focus_mm);

// Reusable per camera: keeps the vignetting map and the distortion maps.
class ImageFormer {
 public:
  // Throws loupe::Error for invalid options or camera.
  ImageFormer(const Camera& camera, const ImagingOptions& options);
  ~ImageFormer();
  ImageFormer(ImageFormer&&) noexcept;
  ImageFormer& operator=(ImageFormer&&) noexcept;

  // rendering: depth_mm (CV_32FC1) and, for the ring light, color (CV_8UC3, BGR) of the camera's
  // size; mask (CV_8UC1) where it has one, else parts are where depth_mm != 0; coverage
  // (CV_32FC1) where it has one: then a pixel a silhouette crosses shows part and background in
  // the proportion the part covers it, and silhouettes keep their sub-pixel position (without it
  // a near-vertical edge snaps to whole pixels for hundreds of rows). The rendering is the ideal
  // (undistorted) image. Returns CV_8UC1. Same seed and frame_index: same frame.
  cv::Mat form(const RenderResult& rendering, std::uint64_t frame_index) const;

  // The intermediate stages, for tests and tools.
  cv::Mat radiance(const RenderResult& rendering) const;  // illumination only, CV_32FC1
  double focus_mm(const RenderResult& rendering) const;   // configured or autofocus
  const ImagingOptions& options() const { return options_; }
  const cv::Mat& electrons_per_radiance() const { return electrons_per_radiance_; }

 private:
  void radiance_into(const RenderResult& rendering, cv::Mat& out) const;

  Camera camera_;
  ImagingOptions options_;
  cv::Mat electrons_per_radiance_;  // CV_32FC1: exposure * full well * vignetting
  std::unique_ptr<DistortionWarp> warp_;
};

// One-off convenience (recomputes the per-camera maps each call; use ImageFormer in loops).
cv::Mat form_image(const RenderResult& rendering, const Camera& camera, const ImagingOptions& options,
                   std::uint64_t frame_index);

}  // namespace loupe::hw
