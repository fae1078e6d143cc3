// Image formation of the simulated bench on synthetic renderings (no GL): step edges at known
// depths, flat fields, and the options' checks.
#include "hw/image_formation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/json_reader.h"
#include "render/renderer.h"

namespace loupe::hw {
namespace {

constexpr int kW = 240, kH = 120;

Camera telecentric_camera(int w = kW, int h = kH) {
  Camera c;
  c.name = "C2";
  c.width = w;
  c.height = h;
  c.intrinsics = TelecentricIntrinsics{435.0, 435.0, (w - 1) / 2.0, (h - 1) / 2.0};
  c.near_mm = -500;
  c.far_mm = 500;
  return c;
}

Camera pinhole_camera(int w = kW, int h = kH) {
  Camera c;
  c.name = "CCD-1";
  c.width = w;
  c.height = h;
  PinholeIntrinsics p;
  p.fx = p.fy = 7692.307692308;
  p.cx = (w - 1) / 2.0;
  p.cy = (h - 1) / 2.0;
  c.intrinsics = p;
  c.near_mm = 50;
  c.far_mm = 200;
  return c;
}

// Parts cover the columns [x0, x1) at depth z with grey level `grey`; the rest is background.
void paint(RenderResult& r, int x0, int x1, float z, int grey) {
  if (r.depth_mm.empty()) {
    r.depth_mm = cv::Mat(kH, kW, CV_32FC1, cv::Scalar(0));
    r.mask = cv::Mat(kH, kW, CV_8UC1, cv::Scalar(0));
    r.color = cv::Mat(kH, kW, CV_8UC3, cv::Scalar::all(30));
  }
  const cv::Rect cols(x0, 0, x1 - x0, kH);
  r.depth_mm(cols).setTo(z);
  r.mask(cols).setTo(255);
  r.color(cols).setTo(cv::Scalar::all(grey));
}

ImagingOptions quiet_options() {
  ImagingOptions o;
  o.vignetting = 0.0;
  o.diffraction = false;
  o.sensor.shot_noise = false;
  o.sensor.read_noise = false;
  return o;
}

// 10-90 % width (px) of the one edge in a horizontal profile averaged over the middle rows.
double edge_width_px(const cv::Mat& image) {
  cv::Mat f;
  image.convertTo(f, CV_64FC1);
  cv::Mat profile;
  cv::reduce(f(cv::Rect(0, kH / 4, f.cols, kH / 2)), profile, 0, cv::REDUCE_AVG);
  const double* p = profile.ptr<double>();
  const double left = p[2], right = p[f.cols - 3];
  auto crossing = [&](double level) {
    for (int x = 0; x + 1 < f.cols; ++x) {
      const double a = (p[x] - right) / (left - right), b = (p[x + 1] - right) / (left - right);
      if ((a - level) * (b - level) <= 0.0 && a != b) return x + (a - level) / (a - b);
    }
    return -1.0;
  };
  return std::abs(crossing(0.1) - crossing(0.9));
}

cv::Mat blurred_step(const Camera& camera, const ImagingOptions& options, float z) {
  RenderResult r;
  paint(r, 0, kW / 2, z, 220);
  const ImageFormer former(camera, options);
  const DefocusModel model = defocus_model(camera, options, former.focus_mm(r));
  cv::Mat coc(kH, kW, CV_32FC1, cv::Scalar(static_cast<float>(model.signed_coc_px(z))));
  DefocusBlurOptions blur = options.blur;
  blur.in_focus_sigma_px = model.in_focus_sigma_px;
  return defocus_blur(former.radiance(r), coc, r.mask, static_cast<float>(options.background_level), blur);
}

constexpr double kGaussian10To90 = 2.5631;  // 10-90 % width of a Gaussian ESF in sigmas

TEST(DefocusBlur, InFocusEdgeIsAboutOnePixel) {
  ImagingOptions o = quiet_options();
  o.focus_distance_mm = 40.0;
  EXPECT_LT(edge_width_px(blurred_step(telecentric_camera(), o, 40.0f)), 1.01);
  // And through the whole pipeline to 8 bits.
  RenderResult r;
  paint(r, 0, kW / 2, 40.0f, 220);
  EXPECT_LT(edge_width_px(form_image(r, telecentric_camera(), o, 0)), 1.1);
}

TEST(DefocusBlur, TelecentricBlurGrowsWithDefocusAndMatchesTheCoc) {
  ImagingOptions o = quiet_options();
  o.focus_distance_mm = 40.0;
  const Camera camera = telecentric_camera();
  double previous = 0.0;
  for (double dz : {0.1, 0.2, 0.4, 0.8}) {
    for (double sign : {-1.0, 1.0}) {
      const float z = static_cast<float>(40.0 + sign * dz);
      const double coc = 2.0 * o.numerical_aperture * dz * 435.0;  // the configured CoC, by hand
      EXPECT_NEAR(std::abs(defocus_model(camera, o, 40.0).signed_coc_px(z)), coc, 1e-4);
      const double width = edge_width_px(blurred_step(camera, o, z));
      const double expected = kGaussian10To90 * coc / 4.0;
      EXPECT_NEAR(width, expected, 0.12 * expected + 0.3) << "dz " << sign * dz << " mm";
      EXPECT_GT(width, previous * 0.999);
    }
    previous = edge_width_px(blurred_step(camera, o, static_cast<float>(40.0 + dz)));
  }
}

TEST(DefocusBlur, PinholeCocIsTheThinLensOne) {
  ImagingOptions o = quiet_options();
  o.f_number = 8.0;
  const double s = 100.0;
  o.focus_distance_mm = s;
  const Camera camera = pinhole_camera();
  // Textbook CoC on the sensor: f^2 / (N (s - f)) |z - s| / z, with the lens focused so that its
  // image distance is fx * pitch.
  const double pitch = 3.45e-3, v = 7692.307692308 * pitch, f = s * v / (s + v);
  double previous = 0.0;
  for (double z : {100.0, 100.5, 101.0, 102.0, 104.0}) {
    const double coc = f * f / (8.0 * (s - f)) * std::abs(z - s) / z / pitch;
    EXPECT_NEAR(std::abs(defocus_model(camera, o, s).signed_coc_px(z)), coc, 1e-6 * (1 + coc));
    const double width = edge_width_px(blurred_step(camera, o, static_cast<float>(z)));
    const double expected = std::max(kGaussian10To90 * coc / 4.0, 0.8);
    EXPECT_NEAR(width, expected, 0.12 * expected + 0.3) << "z " << z << " mm";
    EXPECT_GE(width, previous);
    previous = width;
  }
  EXPECT_LT(defocus_model(camera, o, s).signed_coc_px(99.0), 0.0);  // in front: negative
}

TEST(DefocusBlur, DiffractionGivesTheAiryWidthInFocus) {
  ImagingOptions o = quiet_options();
  o.diffraction = true;
  o.focus_distance_mm = 40.0;
  const double sigma = 0.21 * 550e-6 / o.numerical_aperture * 435.0;
  EXPECT_NEAR(defocus_model(telecentric_camera(), o, 40.0).in_focus_sigma_px, sigma, 1e-9);
  EXPECT_NEAR(edge_width_px(blurred_step(telecentric_camera(), o, 40.0f)), kGaussian10To90 * sigma,
              0.1 * kGaussian10To90 * sigma);
}

// A blurred part in front spreads over a sharp one behind; a sharp part in front stays sharp.
TEST(DefocusBlur, ForegroundSilhouettesBlurOverWhatIsBehind) {
  ImagingOptions o = quiet_options();
  o.focus_distance_mm = 40.0;
  const Camera camera = telecentric_camera();
  const DefocusModel model = defocus_model(camera, o, 40.0);
  auto blur_two = [&](float z_left, float z_right) {
    RenderResult r;
    paint(r, 0, kW / 2, z_left, 220);
    paint(r, kW / 2, kW, z_right, 60);
    cv::Mat coc(kH, kW, CV_32FC1);
    for (int x = 0; x < kW; ++x)
      coc.col(x).setTo(static_cast<float>(model.signed_coc_px(x < kW / 2 ? z_left : z_right)));
    return defocus_blur(ImageFormer(camera, o).radiance(r), coc, r.mask, 0.06f, o.blur);
  };
  const double coc = 2.0 * o.numerical_aperture * 0.4 * 435.0;  // 10.4 px
  // Left part 0.4 mm in front of the focal plane, right part in focus behind it.
  const double spread = edge_width_px(blur_two(39.6f, 40.0f));
  EXPECT_NEAR(spread, kGaussian10To90 * coc / 4.0, 0.2 * kGaussian10To90 * coc / 4.0);
  // Left part in focus in front of a right part 0.4 mm behind the focal plane: the edge is the
  // near part's, sharp, and its radiance does not bleed into the blurred part behind.
  const cv::Mat sharp = blur_two(40.0f, 40.4f);
  EXPECT_LT(edge_width_px(sharp), 1.5);
  const float* row = sharp.ptr<float>(kH / 2);
  EXPECT_NEAR(row[kW / 2 + 2], 60.0f / 255.0f, 0.02);
  EXPECT_NEAR(row[kW / 2 - 1], 220.0f / 255.0f, 0.01);
}

// One surface split between two blur levels shows no seam (no background leaking through).
TEST(DefocusBlur, NoSeamsBetweenLevels) {
  cv::Mat radiance(kH, kW, CV_32FC1, cv::Scalar(0.5f)), coc(kH, kW, CV_32FC1);
  for (int x = 0; x < kW; ++x) coc.col(x).setTo(static_cast<float>(x) / kW * 30.0f - 10.0f);
  const cv::Mat mask(kH, kW, CV_8UC1, cv::Scalar(255));
  const cv::Mat out = defocus_blur(radiance, coc, mask, 0.0f, DefocusBlurOptions{});
  double lo, hi;
  cv::minMaxLoc(out, &lo, &hi);
  EXPECT_NEAR(lo, 0.5, 0.01);
  EXPECT_NEAR(hi, 0.5, 0.01);
}

TEST(ImageFormation, BackLightGivesDarkSilhouettesOnABrightField) {
  ImagingOptions o = quiet_options();
  o.illumination = Illumination::kBackLight;
  RenderResult r;
  paint(r, 80, 160, 40.0f, 200);
  const cv::Mat image = form_image(r, telecentric_camera(), o, 0);
  ASSERT_EQ(image.type(), CV_8UC1);
  EXPECT_NEAR(image.at<std::uint8_t>(kH / 2, 120), o.silhouette_level * o.exposure * 255, 1.0);
  EXPECT_NEAR(image.at<std::uint8_t>(kH / 2, 20), o.back_light_level * o.exposure * 255, 1.0);
}

TEST(ImageFormation, RingLightShadingFollowsTheColour) {
  ImagingOptions o = quiet_options();
  RenderResult r;
  paint(r, 20, 100, 40.0f, 100);
  paint(r, 140, 220, 40.0f, 200);
  const cv::Mat image = form_image(r, telecentric_camera(), o, 0);
  const double k = o.exposure * o.ring_light_gain;
  EXPECT_NEAR(image.at<std::uint8_t>(kH / 2, 60), 100 * k, 1.0);
  EXPECT_NEAR(image.at<std::uint8_t>(kH / 2, 180), 200 * k, 1.0);
  EXPECT_NEAR(image.at<std::uint8_t>(kH / 2, 120), o.background_level * o.exposure * 255, 1.0);
}

TEST(ImageFormation, RingLightFallsOffWithTheSquareOfTheDistanceFromTheLight) {
  ImagingOptions o = quiet_options();
  o.defocus = false;
  o.focus_distance_mm = 45.5;
  o.ring_light_falloff = true;
  RenderResult r;
  paint(r, 20, 100, 45.5f, 200);   // in the focal plane: the gain as calibrated
  paint(r, 140, 220, 50.0f, 200);  // 4.5 mm behind it (paper 000: A's top under B's levers)
  const double k = o.exposure * o.ring_light_gain;
  cv::Mat image = form_image(r, telecentric_camera(), o, 0);
  EXPECT_NEAR(image.at<std::uint8_t>(kH / 2, 60), 200 * k, 1.0);
  EXPECT_NEAR(image.at<std::uint8_t>(kH / 2, 180), 200 * k * std::pow(45.5 / 50.0, 2), 1.0);
  // A light 100 mm from the focal plane: (100 / 104.5)^2.
  o.ring_light_distance_mm = 100.0;
  image = form_image(r, telecentric_camera(), o, 0);
  EXPECT_NEAR(image.at<std::uint8_t>(kH / 2, 180), 200 * k * std::pow(100.0 / 104.5, 2), 1.0);
  // Off: the colour alone.
  o.ring_light_falloff = false;
  image = form_image(r, telecentric_camera(), o, 0);
  EXPECT_NEAR(image.at<std::uint8_t>(kH / 2, 180), 200 * k, 1.0);
  o.ring_light_distance_mm = -1.0;
  EXPECT_THROW(o.check(), Error);
}

TEST(ImageFormation, VignettingFallsOffRadiallyAsConfigured) {
  ImagingOptions o = quiet_options();
  o.illumination = Illumination::kBackLight;
  o.vignetting = 0.3;
  o.exposure = 0.9;
  const int w = 401, h = 301;
  const Camera camera = telecentric_camera(w, h);
  RenderResult r;
  r.depth_mm = cv::Mat(h, w, CV_32FC1, cv::Scalar(0));
  const cv::Mat image = form_image(r, camera, o, 0);
  const double k = 1.0 / std::sqrt(1.0 - o.vignetting) - 1.0;
  const double r_max = std::hypot(200.0, 150.0);
  for (double rho : {0.0, 0.25, 0.5, 0.75, 1.0}) {
    const int u = 200 + static_cast<int>(std::lround(rho * 200.0));
    const int v = 150 + static_cast<int>(std::lround(rho * 150.0));
    const double rr = std::hypot(u - 200.0, v - 150.0) / r_max;
    const double expected = 0.9 * 255.0 / std::pow(1.0 + k * rr * rr, 2);
    EXPECT_NEAR(image.at<std::uint8_t>(v, u), expected, 0.51) << "rho " << rho;
  }
  EXPECT_NEAR(image.at<std::uint8_t>(h - 1, w - 1), 0.9 * 255 * 0.7, 0.51);  // the corner
  // Radial: the same value on a circle.
  EXPECT_NEAR(image.at<std::uint8_t>(150, 200 + 120), image.at<std::uint8_t>(150 + 120, 200), 1);
}

struct FlatFieldStats {
  double mean, variance;
};
FlatFieldStats flat_field(const ImagingOptions& o, std::uint64_t frame = 0) {
  const int w = 500, h = 400;
  RenderResult r;
  r.depth_mm = cv::Mat(h, w, CV_32FC1, cv::Scalar(0));
  const cv::Mat image = form_image(r, telecentric_camera(w, h), o, frame);
  cv::Scalar mean, stddev;
  cv::meanStdDev(image, mean, stddev);
  return {mean[0], stddev[0] * stddev[0]};
}

TEST(SensorNoise, FlatFieldMeanAndVarianceAreShotPlusReadPlusQuantisation) {
  for (double electrons : {2000.0, 9000.0}) {
    ImagingOptions o;
    o.illumination = Illumination::kBackLight;
    o.vignetting = 0.0;
    o.sensor.gain = electrons < 5000 ? 4.0 : 1.0;
    o.exposure = electrons / o.sensor.full_well_e;
    const double g = o.sensor.dn_per_electron();
    const FlatFieldStats s = flat_field(o);
    const double variance = g * g * (electrons + o.sensor.read_noise_e * o.sensor.read_noise_e) + 1.0 / 12.0;
    EXPECT_NEAR(s.mean, g * electrons, 0.02);
    EXPECT_NEAR(s.variance, variance, 0.03 * variance) << electrons << " e-";
  }
}

TEST(SensorNoise, LowLightIsPoisson) {
  ImagingOptions o;
  o.illumination = Illumination::kBackLight;
  o.vignetting = 0.0;
  o.sensor.gain = 40.0;  // 0.68 DN per electron
  o.sensor.read_noise_e = 1.0;
  o.sensor.black_level_dn = 20.0;
  o.exposure = 10.0 / o.sensor.full_well_e;  // 10 electrons
  const double g = o.sensor.dn_per_electron();
  const FlatFieldStats s = flat_field(o);
  EXPECT_NEAR(s.mean, 20.0 + g * 10.0, 0.03);
  const double variance = g * g * (10.0 + 1.0) + 1.0 / 12.0;
  EXPECT_NEAR(s.variance, variance, 0.04 * variance);
}

TEST(SensorNoise, SameSeedAndFrameReproduceOthersDiffer) {
  ImagingOptions o;
  RenderResult r;
  paint(r, 60, 180, 40.0f, 180);
  const Camera camera = telecentric_camera();
  const cv::Mat a = form_image(r, camera, o, 7), b = form_image(r, camera, o, 7);
  const cv::Mat c = form_image(r, camera, o, 8);
  o.seed = 1;
  const cv::Mat d = form_image(r, camera, o, 7);
  EXPECT_EQ(cv::countNonZero(a != b), 0);
  EXPECT_GT(cv::countNonZero(a != c), kW * kH / 4);
  EXPECT_GT(cv::countNonZero(a != d), kW * kH / 4);
}

TEST(SensorNoise, ClipsToEightBits) {
  ImagingOptions o;
  o.illumination = Illumination::kBackLight;
  o.vignetting = 0.0;
  o.exposure = 2.0;  // twice the full well
  EXPECT_NEAR(flat_field(o).mean, 255.0, 1e-9);
  o.back_light_level = 1e-6;  // dark: read noise below zero clips at 0
  o.exposure = 0.75;
  const FlatFieldStats dark = flat_field(o);
  EXPECT_GT(dark.mean, 0.0);
  EXPECT_LT(dark.mean, 0.5);
}

TEST(ImageFormation, AutofocusIsTheMedianPartDepth) {
  RenderResult r;
  paint(r, 0, 50, 38.0f, 100);
  paint(r, 50, 160, 41.0f, 100);
  EXPECT_FLOAT_EQ(ImageFormer(telecentric_camera(), ImagingOptions{}).focus_mm(r), 41.0);
}

TEST(ImageFormation, LensDistortionWarpsTheImage) {
  Camera camera = pinhole_camera();
  PinholeIntrinsics p = camera.pinhole();
  p.distortion = {-0.5, 0.0, 0.0, 0.0, 0.0};
  camera.intrinsics = p;
  ImagingOptions o = quiet_options();
  o.focus_distance_mm = 100.0;
  RenderResult r;
  paint(r, 200, 240, 100.0f, 200);
  const cv::Mat warped = form_image(r, camera, o, 0);
  o.lens_distortion = false;
  const cv::Mat ideal = form_image(r, camera, o, 0);
  EXPECT_GT(cv::countNonZero(warped != ideal), 10);
}

ImagingOptions parse(const nlohmann::json& j) { return imaging_options_from_json(JsonNode(j, "bench.json", "imaging")); }

void expect_error_naming(const nlohmann::json& j, const std::string& key) {
  try {
    parse(j);
    ADD_FAILURE() << "no error for " << j.dump();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("bench.json"), std::string::npos) << e.what();
  }
}

TEST(ImagingOptions, ReadsJsonAndNamesBadKeys) {
  const ImagingOptions o = parse({{"illumination", "back_light"}, {"focus_distance_mm", 40.0},
                                  {"f_number", 11}, {"full_well_e", 20000}, {"seed", 42}});
  EXPECT_EQ(o.illumination, Illumination::kBackLight);
  EXPECT_EQ(*o.focus_distance_mm, 40.0);
  EXPECT_EQ(o.f_number, 11.0);
  EXPECT_EQ(o.sensor.full_well_e, 20000.0);
  EXPECT_EQ(o.seed, 42u);
  EXPECT_FALSE(parse(nlohmann::json::object()).focus_distance_mm.has_value());
  EXPECT_EQ(parse(nlohmann::json::object()).blur.same_surface_levels, -1);
  EXPECT_EQ(parse({{"defocus_same_surface_levels", 3}}).blur.same_surface_levels, 3);

  expect_error_naming({{"f_number", -1}}, "f_number");
  expect_error_naming({{"numerical_aperture", 1.5}}, "numerical_aperture");
  expect_error_naming({{"vignetting", 1.0}}, "vignetting");
  expect_error_naming({{"full_well_e", 0}}, "full_well_e");
  expect_error_naming({{"read_noise_e", -2}}, "read_noise_e");
  expect_error_naming({{"illumination", "laser"}}, "illumination");
  expect_error_naming({{"exposure", "lots"}}, "exposure");
  expect_error_naming({{"seed", -3}}, "seed");
  expect_error_naming({{"focal_number", 8}}, "focal_number");
  expect_error_naming({{"defocus_same_surface_levels", -2}}, "defocus_same_surface_levels");
  expect_error_naming({{"defocus_same_surface_levels", 1.5}}, "defocus_same_surface_levels");
}

TEST(ImagingOptions, CheckNamesTheField) {
  ImagingOptions o;
  o.sensor.gain = 0.0;
  EXPECT_THROW(o.check(), Error);
  try {
    o.check();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("gain"), std::string::npos);
  }
  RenderResult bad;  // no depth
  EXPECT_THROW(form_image(bad, telecentric_camera(), ImagingOptions{}, 0), Error);
}

}  // namespace
}  // namespace loupe::hw
