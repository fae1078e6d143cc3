#include "hw/image_formation.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/json_reader.h"
#include "hw/bench_config.h"
#include "render/distortion_warp.h"
#include "render/renderer.h"

namespace loupe::hw {
namespace {

void require(bool ok, const char* key, const std::string& what, double value) {
  if (!ok) throw Error(std::string(key) + ": must be " + what + ", got " + std::to_string(value));
}
bool finite_positive(double v) { return v > 0.0 && std::isfinite(v); }
bool finite_non_negative(double v) { return v >= 0.0 && std::isfinite(v); }

cv::Mat part_mask_of(const RenderResult& r) {
  if (!r.mask.empty()) return r.mask;
  return r.depth_mm != 0.0f;
}

// Pixels a silhouette crosses without covering their centre have no depth or radiance in the
// rendering (both are sampled at pixel centres). Where the coverage pass says a part covers some
// of such a pixel, it joins the part pixels with the depth and radiance of a neighbour whose
// centre is covered (4-neighbours first, then diagonals); one without any such neighbour (a sliver
// thinner than a pixel) is left out. centre and depth_in are the rendering's; mask and depth get
// them extended (work images of their own); light is extended in place.
void extend_to_covered_edges(const cv::Mat& coverage, const cv::Mat& centre, const cv::Mat& depth_in,
                             cv::Mat& mask, cv::Mat& depth, cv::Mat& light) {
  centre.copyTo(mask);
  depth_in.copyTo(depth);
  static constexpr int kDu[8] = {-1, 1, 0, 0, -1, 1, -1, 1}, kDv[8] = {0, 0, -1, 1, -1, -1, 1, 1};
  for (int r = 0; r < mask.rows; ++r) {
    const float* c = coverage.ptr<float>(r);
    const std::uint8_t* m0 = centre.ptr<std::uint8_t>(r);
    std::uint8_t* m = mask.ptr<std::uint8_t>(r);
    for (int x = 0; x < mask.cols; ++x) {
      if (m0[x] || c[x] <= 0.0f) continue;
      for (int k = 0; k < 8; ++k) {
        const int u = x + kDu[k], v = r + kDv[k];
        if (u < 0 || v < 0 || u >= mask.cols || v >= mask.rows || !centre.at<std::uint8_t>(v, u)) continue;
        m[x] = 255;
        depth.at<float>(r, x) = depth_in.at<float>(v, u);
        light.at<float>(r, x) = light.at<float>(v, u);
        break;
      }
    }
  }
}

// Per-thread work images of ImageFormer::form, kept between frames: fresh 20 MB images at every
// stage cost more in page faults than the stages themselves. None of them is ever returned.
struct FormBuffers {
  cv::Mat light, grey, mask, depth, coc, blurred, warped;
};
FormBuffers& form_buffers() {
  thread_local FormBuffers b;
  return b;
}

}  // namespace

void ImagingOptions::check() const {
  require(finite_positive(back_light_level), "back_light_level", "> 0", back_light_level);
  require(finite_non_negative(silhouette_level), "silhouette_level", ">= 0", silhouette_level);
  require(finite_non_negative(ring_light_gain), "ring_light_gain", ">= 0", ring_light_gain);
  require(finite_non_negative(background_level), "background_level", ">= 0", background_level);
  if (ring_light_distance_mm)
    require(finite_positive(*ring_light_distance_mm), "ring_light_distance_mm", "> 0", *ring_light_distance_mm);
  if (focus_distance_mm)
    require(std::isfinite(*focus_distance_mm), "focus_distance_mm", "finite", *focus_distance_mm);
  require(finite_positive(f_number), "f_number", "> 0", f_number);
  require(finite_positive(numerical_aperture) && numerical_aperture < 1.0, "numerical_aperture",
          "in (0, 1)", numerical_aperture);
  require(finite_positive(pixel_pitch_um), "pixel_pitch_um", "> 0", pixel_pitch_um);
  require(finite_positive(wavelength_nm), "wavelength_nm", "> 0", wavelength_nm);
  require(vignetting >= 0.0 && vignetting < 1.0, "vignetting", "in [0, 1)", vignetting);
  require(finite_positive(exposure), "exposure", "> 0", exposure);
  sensor.check();
  blur.check();
}

ImagingOptions imaging_options_from_json(const JsonNode& node) {
  ImagingOptions o;
  static const std::set<std::string> known = {
      "illumination", "back_light_level", "silhouette_level", "ring_light_gain", "background_level",
      "ring_light_falloff", "ring_light_distance_mm", "focus_distance_mm", "defocus", "defocus_same_surface_levels", "f_number", "numerical_aperture", "pixel_pitch_um",
      "diffraction", "wavelength_nm", "vignetting", "exposure", "full_well_e", "read_noise_e",
      "gain", "black_level_dn", "shot_noise", "read_noise", "lens_distortion", "seed"};
  for (const std::string& key : node.keys())
    if (!known.count(key)) node.at(key).fail("unknown key");
  auto number = [&](const char* key, double& v) {
    if (auto n = node.find(key)) v = n->as_double();
  };
  auto flag = [&](const char* key, bool& v) {
    if (auto n = node.find(key)) v = n->as_bool();
  };
  if (auto n = node.find("illumination")) {
    const std::string s = n->as_string();
    if (s == "back_light") o.illumination = Illumination::kBackLight;
    else if (s == "ring_light") o.illumination = Illumination::kRingLight;
    else n->fail("expected \"back_light\" or \"ring_light\", got \"" + s + "\"");
  }
  number("back_light_level", o.back_light_level);
  number("silhouette_level", o.silhouette_level);
  number("ring_light_gain", o.ring_light_gain);
  number("background_level", o.background_level);
  flag("ring_light_falloff", o.ring_light_falloff);
  if (auto n = node.find("ring_light_distance_mm")) o.ring_light_distance_mm = n->as_double();
  if (auto n = node.find("focus_distance_mm")) o.focus_distance_mm = n->as_double();
  flag("defocus", o.defocus);
  if (auto n = node.find("defocus_same_surface_levels")) {
    const double v = n->as_double();
    if (!(v >= -1.0 && v <= 100.0 && v == std::floor(v))) n->fail("expected an integer from -1 to 100");
    o.blur.same_surface_levels = static_cast<int>(v);
  }
  number("f_number", o.f_number);
  number("numerical_aperture", o.numerical_aperture);
  number("pixel_pitch_um", o.pixel_pitch_um);
  flag("diffraction", o.diffraction);
  number("wavelength_nm", o.wavelength_nm);
  number("vignetting", o.vignetting);
  number("exposure", o.exposure);
  number("full_well_e", o.sensor.full_well_e);
  number("read_noise_e", o.sensor.read_noise_e);
  number("gain", o.sensor.gain);
  number("black_level_dn", o.sensor.black_level_dn);
  flag("shot_noise", o.sensor.shot_noise);
  flag("read_noise", o.sensor.read_noise);
  flag("lens_distortion", o.lens_distortion);
  if (auto n = node.find("seed")) {
    const double s = n->as_double();
    if (!(s >= 0.0 && s < 9007199254740992.0 && s == std::floor(s)))
      n->fail("expected a non-negative integer below 2^53");
    o.seed = static_cast<std::uint64_t>(s);
  }
  try {
    o.check();
  } catch (const Error& e) {
    node.fail(e.what());  // "file: cameras[0].imaging: f_number: must be > 0, got -1"
  }
  return o;
}

ImagingOptions imaging_options_for(const BenchConfig& config, const std::string& camera) {
  for (const CameraImagingConfig& ic : config.cameras)
    if (ic.camera == camera && !ic.imaging.is_null())
      return imaging_options_from_json(JsonNode(ic.imaging, config.file.string(), ic.key_path));
  return ImagingOptions{};
}

double DefocusModel::signed_coc_px(double z_mm) const {
  if (telecentric) return coc_per_mm * (z_mm - focus_mm);
  if (z_mm <= 0.0) return 0.0;
  return aperture_times_f * (1.0 / focus_mm - 1.0 / z_mm);
}

DefocusModel defocus_model(const Camera& camera, const ImagingOptions& options, double focus_mm) {
  DefocusModel d;
  d.focus_mm = focus_mm;
  const double lambda_mm = options.wavelength_nm * 1e-6;
  if (!camera.is_pinhole()) {
    // Geometric blur: the cone of half-angle asin(NA) cut at the defocus, ~ 2 NA dz across.
    const TelecentricIntrinsics& t = camera.telecentric();
    const double px_per_mm = 0.5 * (std::abs(t.sx) + std::abs(t.sy));
    d.telecentric = true;
    d.coc_per_mm = 2.0 * options.numerical_aperture * px_per_mm;
    // Gaussian fit of the Airy pattern: sigma = 0.21 lambda / NA (object side).
    if (options.diffraction) d.in_focus_sigma_px = 0.21 * lambda_mm / options.numerical_aperture * px_per_mm;
    return d;
  }
  if (!(focus_mm > 0.0))
    throw Error("camera " + camera.name + ": focus_distance_mm must be > 0 for a pinhole camera, got " +
                std::to_string(focus_mm));
  const PinholeIntrinsics& p = camera.pinhole();
  const double f_px = 0.5 * (p.fx + p.fy);
  const double pitch_mm = options.pixel_pitch_um * 1e-3;
  // The lens is focused on focus_mm with its image plane at v = f_px * pitch: thin lens
  // 1/f = 1/s + 1/v; the aperture is f / N; a point at z images to a disc A v |1/s - 1/z|.
  const double v = f_px * pitch_mm;
  const double focal = focus_mm * v / (focus_mm + v);
  const double aperture = focal / options.f_number;
  d.aperture_times_f = aperture * f_px;
  // Image-side NA = A / (2 v): sigma = 0.21 lambda / NA on the sensor.
  if (options.diffraction) d.in_focus_sigma_px = 0.42 * lambda_mm * v / aperture / pitch_mm;
  return d;
}

ImageFormer::ImageFormer(const Camera& camera, const ImagingOptions& options)
    : camera_(camera), options_(options) {
  camera_.validate();
  options_.check();
  // cos^4 law: V = 1 / (1 + k rho^2)^2 (tan theta = sqrt(k) rho), rho = 1 at the farthest
  // corner from the principal point, k chosen so that V(1) = 1 - vignetting.
  Eigen::Vector2d centre = camera.is_pinhole()
                               ? Eigen::Vector2d(camera.pinhole().cx, camera.pinhole().cy)
                               : Eigen::Vector2d(camera.telecentric().cx, camera.telecentric().cy);
  double r_max = 0.0;
  for (double u : {0.0, camera.width - 1.0})
    for (double w : {0.0, camera.height - 1.0}) r_max = std::max(r_max, std::hypot(u - centre.x(), w - centre.y()));
  const double k = 1.0 / std::sqrt(1.0 - options_.vignetting) - 1.0;
  const double scale = options_.exposure * options_.sensor.full_well_e;
  electrons_per_radiance_.create(camera.height, camera.width, CV_32FC1);
  for (int r = 0; r < camera.height; ++r) {
    float* e = electrons_per_radiance_.ptr<float>(r);
    const double dy2 = (r - centre.y()) * (r - centre.y());
    for (int c = 0; c < camera.width; ++c) {
      const double rho2 = ((c - centre.x()) * (c - centre.x()) + dy2) / (r_max * r_max);
      const double q = 1.0 + k * rho2;
      e[c] = static_cast<float>(scale / (q * q));
    }
  }
  if (options_.lens_distortion && camera.is_pinhole() && camera.pinhole().has_distortion())
    warp_ = std::make_unique<DistortionWarp>(camera.pinhole(), cv::Size(camera.width, camera.height));
}

ImageFormer::~ImageFormer() = default;
ImageFormer::ImageFormer(ImageFormer&&) noexcept = default;
ImageFormer& ImageFormer::operator=(ImageFormer&&) noexcept = default;

cv::Mat ImageFormer::radiance(const RenderResult& rendering) const {
  cv::Mat out;
  radiance_into(rendering, out);
  return out;
}

void ImageFormer::radiance_into(const RenderResult& rendering, cv::Mat& out) const {
  const cv::Size size(camera_.width, camera_.height);
  const std::string where = "image formation for camera " + camera_.name + ": ";
  if (rendering.depth_mm.type() != CV_32FC1 || rendering.depth_mm.size() != size)
    throw Error(where + "the rendering needs depth_mm (CV_32FC1) of the camera's size");
  if (!rendering.mask.empty() && (rendering.mask.type() != CV_8UC1 || rendering.mask.size() != size))
    throw Error(where + "the rendering's mask must be CV_8UC1 of the camera's size");
  const cv::Mat mask = part_mask_of(rendering);
  out.create(size, CV_32FC1);
  if (options_.illumination == Illumination::kBackLight) {
    out.setTo(options_.back_light_level);
    out.setTo(options_.silhouette_level, mask);
    return;
  }
  if (rendering.color.type() != CV_8UC3 || rendering.color.size() != size)
    throw Error(where + "ring light needs the rendering's color (CV_8UC3) of the camera's size");
  cv::Mat& grey = form_buffers().grey;
  cv::cvtColor(rendering.color, grey, cv::COLOR_BGR2GRAY);
  grey.convertTo(out, CV_32FC1, options_.ring_light_gain / 255.0);
  const double focus = options_.ring_light_falloff ? focus_mm(rendering) : 0.0;
  const double light_to_focus = options_.ring_light_distance_mm.value_or(focus);
  const bool falloff = options_.ring_light_falloff && light_to_focus > 0.0;
  const float background = static_cast<float>(options_.background_level);
  for (int r = 0; r < out.rows; ++r) {
    const float* z = rendering.depth_mm.ptr<float>(r);
    const std::uint8_t* m = mask.ptr<std::uint8_t>(r);
    float* o = out.ptr<float>(r);
    for (int c = 0; c < out.cols; ++c) {
      if (!m[c]) {
        o[c] = background;
        continue;
      }
      if (!falloff) continue;
      // Distance from the light; faces nearer than a tenth of it are clamped (never closer).
      const double d = std::max(light_to_focus + (z[c] - focus), 0.1 * light_to_focus);
      o[c] *= static_cast<float>((light_to_focus / d) * (light_to_focus / d));
    }
  }
}

double ImageFormer::focus_mm(const RenderResult& rendering) const {
  if (options_.focus_distance_mm) return *options_.focus_distance_mm;
  // Autofocus as an operator would: on the median depth of the parts (ring light) or of their
  // silhouette outlines, which are all a back-lit image shows (sampled every third pixel).
  const cv::Mat mask = part_mask_of(rendering);
  const bool outline_only = options_.illumination == Illumination::kBackLight;
  std::vector<float> depths;
  for (int r = 1; r + 1 < mask.rows; ++r) {
    const std::uint8_t* m = mask.ptr<std::uint8_t>(r);
    const float* z = rendering.depth_mm.ptr<float>(r);
    for (int c = 1; c + 1 < mask.cols; ++c) {
      if (!m[c]) continue;
      if (outline_only) {
        if (m[c - 1] && m[c + 1] && mask.ptr<std::uint8_t>(r - 1)[c] && mask.ptr<std::uint8_t>(r + 1)[c]) continue;
      } else if ((r + c) % 3) {
        continue;
      }
      depths.push_back(z[c]);
    }
  }
  if (depths.empty()) return camera_.is_pinhole() ? 0.5 * (camera_.near_mm + camera_.far_mm) : 0.0;
  auto mid = depths.begin() + static_cast<std::ptrdiff_t>(depths.size() / 2);
  std::nth_element(depths.begin(), mid, depths.end());
  return *mid;
}

cv::Mat ImageFormer::form(const RenderResult& rendering, std::uint64_t frame_index) const {
  FormBuffers& buf = form_buffers();
  cv::Mat& light = buf.light;
  radiance_into(rendering, light);
  const float background = static_cast<float>(
      options_.illumination == Illumination::kBackLight ? options_.back_light_level : options_.background_level);
  cv::Mat mask = part_mask_of(rendering);
  cv::Mat depth = rendering.depth_mm;
  const cv::Mat& coverage = rendering.coverage;
  if (!coverage.empty()) {
    if (coverage.type() != CV_32FC1 || coverage.size() != light.size()) {
      throw Error("image formation for camera " + camera_.name + ": the rendering's coverage must be CV_32FC1 of the camera's size");
    }
    extend_to_covered_edges(coverage, mask, depth, buf.mask, buf.depth, light);
    mask = buf.mask, depth = buf.depth;
  }
  cv::Mat* formed = &light;
  if (options_.defocus) {
    const DefocusModel model = defocus_model(camera_, options_, focus_mm(rendering));
    cv::Mat& coc = buf.coc;
    coc.create(light.size(), CV_32FC1);
    // Depths outside the rendered range are glitches of the depth read-back (seen: single
    // pixels far behind the camera); they must not open a huge blur level.
    const float z_lo = static_cast<float>(camera_.near_mm), z_hi = static_cast<float>(camera_.far_mm);
    for (int r = 0; r < coc.rows; ++r) {
      const float* z = depth.ptr<float>(r);
      const std::uint8_t* m = mask.ptr<std::uint8_t>(r);
      float* c = coc.ptr<float>(r);
      for (int x = 0; x < coc.cols; ++x)
        c[x] = m[x] ? static_cast<float>(model.signed_coc_px(std::clamp(z[x], z_lo, z_hi))) : 0.0f;
    }
    DefocusBlurOptions blur = options_.blur;
    blur.in_focus_sigma_px = model.in_focus_sigma_px;
    defocus_blur(light, coc, mask, background, blur, coverage, buf.blurred);
    formed = &buf.blurred;
  } else if (!coverage.empty()) {
    // In focus: a pixel a silhouette crosses shows part and background in proportion.
    for (int r = 0; r < light.rows; ++r) {
      const float* c = coverage.ptr<float>(r);
      const std::uint8_t* m = mask.ptr<std::uint8_t>(r);
      float* l = light.ptr<float>(r);
      for (int x = 0; x < light.cols; ++x) {
        if (m[x]) l[x] = c[x] * l[x] + (1.0f - c[x]) * background;
      }
    }
  }
  if (warp_) {
    warp_->apply(*formed, buf.warped, cv::INTER_LINEAR, cv::Scalar::all(background));
    formed = &buf.warped;
  }
  cv::multiply(*formed, electrons_per_radiance_, *formed);
  return expose_sensor(*formed, options_.sensor, options_.seed, frame_index);
}

cv::Mat form_image(const RenderResult& rendering, const Camera& camera, const ImagingOptions& options,
                   std::uint64_t frame_index) {
  return ImageFormer(camera, options).form(rendering, frame_index);
}

}  // namespace loupe::hw
