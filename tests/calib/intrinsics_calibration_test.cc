// Zhang intrinsics through OpenCV: OpenCV's own result on its sample chessboard images
// (Debian's opencv-doc, expected values read from its left_intrinsics.yml at test time), exact
// recovery of a known camera from synthetic correspondences (through a --points file), the
// calibration flags, the hold-out check and the errors for bad input.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <regex>

#include "calib/board_detection.h"
#include "calib/intrinsics_calibration.h"
#include "calib/intrinsics_points_file.h"
#include "core/error.h"

namespace loupe::calib {
namespace {

namespace fs = std::filesystem;

const fs::path kSampleDir = "/usr/share/doc/opencv-doc/examples/data";

// The sample's images: left01.jpg ... left14.jpg (13 of them; left10 is not shipped).
std::vector<fs::path> sample_images() {
  std::vector<fs::path> files;
  const std::regex name("left[0-9][0-9]\\.jpg");
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(kSampleDir, ec)) {
    if (std::regex_match(e.path().filename().string(), name)) files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

struct SampleExpectation {
  cv::Size image_size, board_size;
  double square_size = 0, aspect_ratio = 1, avg_error = 0;
  int flags = 0, nframes = 0;
  cv::Matx33d K;
};

SampleExpectation read_sample_yml() {
  cv::FileStorage fs((kSampleDir / "left_intrinsics.yml").string(), cv::FileStorage::READ);
  SampleExpectation e;
  e.image_size = {static_cast<int>(fs["image_width"]), static_cast<int>(fs["image_height"])};
  e.board_size = {static_cast<int>(fs["board_width"]), static_cast<int>(fs["board_height"])};
  e.square_size = static_cast<double>(fs["square_size"]);
  e.flags = static_cast<int>(fs["flags"]);
  e.nframes = static_cast<int>(fs["nframes"]);
  if (!fs["aspectRatio"].empty()) e.aspect_ratio = static_cast<double>(fs["aspectRatio"]);
  e.avg_error = static_cast<double>(fs["avg_reprojection_error"]);
  cv::Mat K;
  fs["camera_matrix"] >> K;
  e.K = cv::Matx33d(K);
  return e;
}

struct SampleRun {
  std::vector<CalibrationView> views;
  std::vector<std::string> failed;
  IntrinsicsCalibration calibration;
};

SampleRun calibrate_sample(const SampleExpectation& e, BoardDetector detector,
                           const BoardDetectionOptions& options = {}) {
  BoardSpec spec;
  spec.detector = detector;
  spec.size = e.board_size;
  spec.square_mm = e.square_size * 1000.0;  // the sample was run with the square in metres
  SampleRun run;
  for (const fs::path& file : sample_images()) {
    const cv::Mat image = cv::imread(file.string(), cv::IMREAD_GRAYSCALE);
    EXPECT_EQ(image.size(), e.image_size) << file;
    BoardDetection d = detect_board(image, spec, options);
    if (d.found) {
      run.views.push_back({file.filename().string(), d.object_points, d.image_points});
    } else {
      run.failed.push_back(file.string() + ": " + d.failure_reason);
    }
  }
  run.calibration =
      calibrate_intrinsics(run.views, e.image_size, IntrinsicsCalibrationOptions::from_opencv_flags(e.flags, e.aspect_ratio));
  return run;
}

void print_figures(const std::string& label, const IntrinsicsCalibration& c, const SampleExpectation& e) {
  std::cout << "[ figures  ] " << label << ": fx " << c.camera_matrix(0, 0) << " (OpenCV " << e.K(0, 0) << ", "
            << 100 * (c.camera_matrix(0, 0) / e.K(0, 0) - 1) << " %), fy " << c.camera_matrix(1, 1) << " (" << e.K(1, 1)
            << "), cx " << c.camera_matrix(0, 2) << " (" << e.K(0, 2) << "), cy " << c.camera_matrix(1, 2) << " ("
            << e.K(1, 2) << "), avg error " << c.rms_px << " px (OpenCV " << e.avg_error << ")\n";
}

TEST(IntrinsicsOnOpenCvSample, ReproducesLeftIntrinsicsYml) {
  if (!fs::exists(kSampleDir / "left_intrinsics.yml") || sample_images().empty()) {
    GTEST_SKIP() << "opencv-doc is not installed (" << kSampleDir << "/left_intrinsics.yml)";
  }
  const SampleExpectation e = read_sample_yml();
  ASSERT_EQ(static_cast<int>(sample_images().size()), e.nframes);
  const SampleRun run = calibrate_sample(e, BoardDetector::kClassic);
  EXPECT_TRUE(run.failed.empty()) << run.failed.front();
  ASSERT_EQ(static_cast<int>(run.views.size()), e.nframes);
  const IntrinsicsCalibration& c = run.calibration;
  print_figures("classic", c, e);
  EXPECT_EQ(c.flags, e.flags);
  EXPECT_NEAR(c.camera_matrix(0, 0), e.K(0, 0), 0.005 * e.K(0, 0));
  EXPECT_NEAR(c.camera_matrix(1, 1), e.K(1, 1), 0.005 * e.K(1, 1));
  EXPECT_NEAR(c.camera_matrix(0, 2), e.K(0, 2), 1.0);
  EXPECT_NEAR(c.camera_matrix(1, 2), e.K(1, 2), 1.0);
  EXPECT_LE(c.rms_px, e.avg_error + 0.02);
  // The fixed aspect ratio holds exactly.
  EXPECT_NEAR(c.camera_matrix(0, 0) / c.camera_matrix(1, 1), e.aspect_ratio, 1e-12);
  // OpenCV's per-view errors and ours agree by definition.
  ASSERT_EQ(c.per_view_rms_px.size(), run.views.size());
  double sum_sq = 0, n = 0;
  for (std::size_t i = 0; i < run.views.size(); ++i) {
    sum_sq += c.per_view_rms_px[i] * c.per_view_rms_px[i] * run.views[i].image_points.size();
    n += run.views[i].image_points.size();
  }
  EXPECT_NEAR(std::sqrt(sum_sq / n), c.rms_px, 1e-6);
  EXPECT_GT(c.std_deviations.fy, 0.0);
  EXPECT_LT(c.std_deviations.fy, 5.0);
  EXPECT_NEAR(c.std_deviations.fx, e.aspect_ratio * c.std_deviations.fy, 1e-12);
  EXPECT_GT(c.std_deviations.cx, 0.0);
  EXPECT_GT(c.std_deviations.distortion[0], 0.0);
  std::cout << "[ figures  ] classic std devs: fy " << c.std_deviations.fy << " cx " << c.std_deviations.cx << " cy "
            << c.std_deviations.cy << " px\n";
  // The hold-out check on the sample.
  const HoldOutCheck h = hold_out_check(run.views, e.image_size, IntrinsicsCalibrationOptions::from_opencv_flags(e.flags, e.aspect_ratio));
  std::cout << "[ figures  ] sample hold-out: whole image max " << h.max_px << " px RMS " << h.rms_px
            << " px; covered part max " << h.covered_max_px << " px RMS " << h.covered_rms_px << " px ("
            << h.not_inverted << " not inverted)\n";
  EXPECT_GT(h.covered_samples, 0);
  EXPECT_LE(h.covered_max_px, h.max_px);
}

TEST(IntrinsicsOnOpenCvSample, SectorBasedDetectorAgrees) {
  if (!fs::exists(kSampleDir / "left_intrinsics.yml") || sample_images().empty()) {
    GTEST_SKIP() << "opencv-doc is not installed (" << kSampleDir << "/left_intrinsics.yml)";
  }
  const SampleExpectation e = read_sample_yml();
  // NORMALIZE_IMAGE alone (no ACCURACY, the default): it finds all 13 boards, 3x faster.
  BoardDetectionOptions options;
  options.sb_flags = cv::CALIB_CB_NORMALIZE_IMAGE;
  const SampleRun run = calibrate_sample(e, BoardDetector::kSectorBased, options);
  for (const std::string& f : run.failed) std::cout << "[ figures  ] sb: not found: " << f << '\n';
  ASSERT_GE(run.views.size(), 10u);
  print_figures("sb", run.calibration, e);
  EXPECT_NEAR(run.calibration.camera_matrix(0, 0), e.K(0, 0), 0.01 * e.K(0, 0));
  EXPECT_NEAR(run.calibration.camera_matrix(0, 2), e.K(0, 2), 3.0);
  EXPECT_NEAR(run.calibration.camera_matrix(1, 2), e.K(1, 2), 3.0);
  EXPECT_LT(run.calibration.rms_px, e.avg_error);
}

// --- synthetic correspondences from a known camera ------------------------------------------

struct KnownCamera {
  cv::Size size{640, 480};
  cv::Matx33d K{810.0, 0, 322.5, 0, 805.0, 243.25, 0, 0, 1};
  std::vector<double> dist{-0.25, 0.08, 0.0012, -0.0008, -0.01};
};

// Views of a 9 x 6, 25 mm board from varied orientations and positions, all inside the image.
std::vector<CalibrationView> synthetic_views(const KnownCamera& cam, int count, double noise_px = 0,
                                             unsigned seed = 1) {
  BoardSpec spec;
  const std::vector<cv::Point3f> board = spec.object_points();
  const cv::Point3d centre(100, 62.5, 0);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_px > 0 ? noise_px : 1.0);
  std::vector<CalibrationView> views;
  for (int i = 0; i < count; ++i) {
    const double a = 2.0 * CV_PI * i / count;
    const cv::Vec3d rvec(0.45 * std::cos(a), 0.45 * std::sin(a), 0.3 * std::sin(2 * a + 0.5));
    cv::Matx33d R;
    cv::Rodrigues(rvec, R);
    const cv::Vec3d target(35 * std::cos(1.7 * a), 25 * std::sin(1.3 * a), 430 + 40 * std::cos(a));
    const cv::Vec3d tvec = target - R * cv::Vec3d(centre.x, centre.y, centre.z);
    std::vector<cv::Point2d> projected;
    std::vector<cv::Point3d> board_d(board.begin(), board.end());
    cv::projectPoints(board_d, rvec, tvec, cv::Mat(cam.K), cam.dist, projected);
    CalibrationView v;
    v.name = "synthetic" + std::to_string(i);
    v.object_points = board;
    for (const cv::Point2d& p : projected) {
      EXPECT_TRUE(p.x > 0 && p.y > 0 && p.x < cam.size.width - 1 && p.y < cam.size.height - 1) << p;
      const double du = noise_px > 0 ? noise(rng) : 0.0, dv = noise_px > 0 ? noise(rng) : 0.0;
      v.image_points.emplace_back(static_cast<float>(p.x + du), static_cast<float>(p.y + dv));
    }
    views.push_back(std::move(v));
  }
  return views;
}

fs::path temp_file(const std::string& name) {
  return fs::temp_directory_path() / ("loupe_intrinsics_" + std::to_string(::getpid()) + "_" + name);
}

void write_points_file(const fs::path& file, const KnownCamera& cam, const std::vector<CalibrationView>& views) {
  nlohmann::json j;
  j["image_size"] = {cam.size.width, cam.size.height};
  j["views"] = nlohmann::json::array();
  for (const CalibrationView& v : views) {
    nlohmann::json view;
    for (const cv::Point3f& X : v.object_points) view["object_points"].push_back({X.x, X.y, X.z});
    // Full double precision of the float image points.
    for (const cv::Point2f& p : v.image_points) view["image_points"].push_back({p.x, p.y});
    j["views"].push_back(view);
  }
  std::ofstream(file) << j.dump();
}

TEST(IntrinsicsFromPoints, RecoversAKnownCameraExactly) {
  const KnownCamera cam;
  const fs::path file = temp_file("exact.json");
  write_points_file(file, cam, synthetic_views(cam, 10));
  const PointsFile points = load_points_file(file);
  fs::remove(file);
  ASSERT_EQ(points.views.size(), 10u);
  EXPECT_EQ(points.image_size, cam.size);
  EXPECT_EQ(points.views[3].name, "views[3]");
  const IntrinsicsCalibration c = calibrate_intrinsics(points.views, points.image_size);
  // Image points are stored as float (~1e-5 px): the recovery is exact to that level.
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(c.camera_matrix(r, k), cam.K(r, k), 2e-3) << r << "," << k;
  }
  ASSERT_EQ(c.distortion.size(), 5u);
  for (std::size_t i = 0; i < 5; ++i) EXPECT_NEAR(c.distortion[i], cam.dist[i], 2e-4) << "term " << i;
  EXPECT_LT(c.rms_px, 1e-4);
  std::cout << "[ figures  ] exact recovery: fx error " << c.camera_matrix(0, 0) - cam.K(0, 0) << " px, cx error "
            << c.camera_matrix(0, 2) - cam.K(0, 2) << " px, k1 error " << c.distortion[0] - cam.dist[0] << ", rms "
            << c.rms_px << " px\n";
  const PinholeIntrinsics in = c.intrinsics();
  EXPECT_DOUBLE_EQ(in.fx, c.camera_matrix(0, 0));
  EXPECT_DOUBLE_EQ(in.cy, c.camera_matrix(1, 2));
  EXPECT_DOUBLE_EQ(in.distortion[4], c.distortion[4]);
  // The extrinsics reproduce the views.
  ASSERT_EQ(c.rvecs.size(), 10u);
  const std::vector<cv::Point2f> p = c.project(points.views[0].object_points, 0);
  EXPECT_LT(cv::norm(p[0] - points.views[0].image_points[0]), 1e-3);
}

TEST(IntrinsicsFromPoints, FlagsFixWhatTheySay) {
  const KnownCamera cam;
  const std::vector<CalibrationView> views = synthetic_views(cam, 8, 0.1);
  IntrinsicsCalibrationOptions o;
  o.fix_aspect = true;
  o.aspect_ratio = 1.25;
  o.zero_tangent = true;
  o.radial_terms = 2;
  o.fix_principal_point = true;
  const IntrinsicsCalibration c = calibrate_intrinsics(views, cam.size, o);
  EXPECT_EQ(c.flags, cv::CALIB_FIX_ASPECT_RATIO | cv::CALIB_ZERO_TANGENT_DIST | cv::CALIB_FIX_K3 |
                         cv::CALIB_FIX_PRINCIPAL_POINT);
  EXPECT_NEAR(c.camera_matrix(0, 0) / c.camera_matrix(1, 1), 1.25, 1e-12);
  EXPECT_EQ(c.distortion[2], 0.0);
  EXPECT_EQ(c.distortion[3], 0.0);
  EXPECT_EQ(c.distortion[4], 0.0);
  EXPECT_NEAR(c.camera_matrix(0, 2), (cam.size.width - 1) / 2.0, 1e-9);
  EXPECT_NEAR(c.camera_matrix(1, 2), (cam.size.height - 1) / 2.0, 1e-9);
  EXPECT_EQ(c.std_deviations.cx, 0.0);  // fixed
  // Round trip through OpenCV's flags.
  const IntrinsicsCalibrationOptions back = IntrinsicsCalibrationOptions::from_opencv_flags(c.flags, 1.25);
  EXPECT_EQ(back.opencv_flags(), c.flags);
  EXPECT_TRUE(back.fix_aspect && back.zero_tangent && back.fix_principal_point);
  EXPECT_EQ(back.radial_terms, 2);
  EXPECT_THROW(IntrinsicsCalibrationOptions::from_opencv_flags(cv::CALIB_USE_INTRINSIC_GUESS), Error);
  EXPECT_THROW(IntrinsicsCalibrationOptions::from_opencv_flags(cv::CALIB_THIN_PRISM_MODEL), Error);
  // The sample's extra FIX_K4 | FIX_K5 are accepted (they change nothing without the rational model).
  EXPECT_EQ(IntrinsicsCalibrationOptions::from_opencv_flags(2 | cv::CALIB_FIX_K4 | cv::CALIB_FIX_K5).opencv_flags(), 2);
}

TEST(IntrinsicsFromPoints, RationalModelGivesEightTermsAndRefusesToDropThem) {
  const KnownCamera cam;
  IntrinsicsCalibrationOptions o;
  o.radial_terms = 6;
  const IntrinsicsCalibration c = calibrate_intrinsics(synthetic_views(cam, 8, 0.1), cam.size, o);
  ASSERT_EQ(c.distortion.size(), 8u);
  EXPECT_EQ(c.flags & cv::CALIB_RATIONAL_MODEL, cv::CALIB_RATIONAL_MODEL);
  EXPECT_LT(c.rms_px, 0.2);
  try {
    (void)c.intrinsics();
    FAIL() << "expected an error for non-zero k4-k6";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("k4-k6"), std::string::npos) << e.what();
  }
}

TEST(IntrinsicsFromPoints, HoldOutHalvesAgreeOnExactDataAndLessOnNoisyData) {
  const KnownCamera cam;
  const HoldOutCheck exact = hold_out_check(synthetic_views(cam, 10), cam.size);
  EXPECT_EQ(exact.views_a, (std::vector<std::size_t>{0, 2, 4, 6, 8}));
  EXPECT_EQ(exact.views_b, (std::vector<std::size_t>{1, 3, 5, 7, 9}));
  EXPECT_GT(exact.samples, 2 * 4000);
  EXPECT_EQ(exact.not_inverted, 0);
  EXPECT_LT(exact.max_px, 0.01);
  const HoldOutCheck noisy = hold_out_check(synthetic_views(cam, 10, 0.3, 7), cam.size);
  EXPECT_GT(noisy.rms_px, exact.rms_px);
  EXPECT_GT(noisy.max_px, 0.01);
  EXPECT_LE(noisy.rms_px, noisy.max_px);
  // Where the boards were, the halves (5 views each) agree to about a pixel; outside, k3
  // extrapolates and they part by tens of pixels at the image corners.
  EXPECT_GT(noisy.covered_samples, 1000);
  EXPECT_LE(noisy.covered_max_px, noisy.max_px);
  EXPECT_LT(noisy.covered_rms_px, 2.0);
  EXPECT_LT(noisy.covered_max_px, 4.0);
  // The disagreement comes from the noise: the same noise pattern ten times smaller gives about a
  // tenth of it.
  const HoldOutCheck quiet = hold_out_check(synthetic_views(cam, 10, 0.03, 7), cam.size);
  EXPECT_GT(noisy.covered_rms_px / quiet.covered_rms_px, 7.0);
  EXPECT_LT(noisy.covered_rms_px / quiet.covered_rms_px, 13.0);
  std::cout << "[ figures  ] hold-out: exact data max " << exact.max_px << " px; 0.3 px noise: whole image max "
            << noisy.max_px << " px, RMS " << noisy.rms_px << " px; covered part max " << noisy.covered_max_px
            << " px, RMS " << noisy.covered_rms_px << " px (0.03 px noise: RMS " << quiet.covered_rms_px
            << " px); rotation " << noisy.rotation_deg << " deg\n";
  // A model against itself differs by nothing.
  const ModelDifference self = model_difference(noisy.a, noisy.a, cam.size, 16);
  EXPECT_LT(self.max_px, 1e-3);
  EXPECT_THROW(hold_out_check(synthetic_views(cam, 3), cam.size), Error);
}

TEST(IntrinsicsFromPoints, BadInputIsAnErrorThatNamesIt) {
  const KnownCamera cam;
  std::vector<CalibrationView> views = synthetic_views(cam, 4);
  views[2].image_points.resize(3);
  views[2].object_points.resize(3);
  try {
    calibrate_intrinsics(views, cam.size);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("synthetic2: at least 4 correspondences"), std::string::npos) << e.what();
  }
  views[2].object_points.resize(2);
  EXPECT_THROW(calibrate_intrinsics(views, cam.size), Error);
  EXPECT_THROW(calibrate_intrinsics({}, cam.size), Error);
  EXPECT_THROW(calibrate_intrinsics(synthetic_views(cam, 4), {0, 480}), Error);
  IntrinsicsCalibrationOptions o;
  o.radial_terms = 4;
  EXPECT_THROW(calibrate_intrinsics(synthetic_views(cam, 4), cam.size, o), Error);
}

void expect_points_error(const std::string& json, const std::string& expected) {
  const fs::path file = temp_file("bad.json");
  std::ofstream(file) << json;
  try {
    load_points_file(file);
    ADD_FAILURE() << "expected an error for " << json;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(file.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
  }
  fs::remove(file);
}

TEST(IntrinsicsFromPoints, MalformedPointsFilesNameTheKey) {
  const std::string pts4 = "[[0,0,0],[1,0,0],[0,1,0],[1,1,0]]", uv4 = "[[0,0],[1,0],[0,1],[1,1]]";
  expect_points_error("{\"views\": []}", "image_size: missing required key");
  expect_points_error("{\"image_size\": [640], \"views\": []}", "image_size: expected [width, height]");
  expect_points_error("{\"image_size\": [640, 0], \"views\": []}", "image_size: width and height must be > 0");
  expect_points_error("{\"image_size\": [640, 480], \"views\": []}", "views: expected at least one view");
  expect_points_error("{\"image_size\": [640, 480], \"views\": [{\"object_points\": " + pts4 +
                          ", \"image_points\": " + uv4 + "}, {\"object_points\": " + pts4 +
                          ", \"image_points\": [[0,0],[1,0],[0,1,2],[1,1]]}]}",
                      "views[1].image_points[2]: expected 2 numbers, got 3");
  expect_points_error("{\"image_size\": [640, 480], \"views\": [{\"object_points\": " + pts4 +
                          ", \"image_points\": [[0,0],[1,0],[0,1]]}]}",
                      "views[0]: 4 object_points but 3 image_points");
  expect_points_error("{\"image_size\": [640, 480], \"views\": [{\"image_points\": " + uv4 + "}]}",
                      "views[0].object_points: missing required key");
  expect_points_error("{\"image_size\": [640, 480], \"views\": [", "invalid JSON");
  EXPECT_THROW(load_points_file(temp_file("nowhere.json")), Error);
}

}  // namespace
}  // namespace loupe::calib
