// Intrinsics YAML files: what we write carries the keys of OpenCV's calibration sample (read back
// with cv::FileStorage as any other tool would) plus the standard deviations, failed views and
// hold-out; load_intrinsics_yaml reads ours, OpenCV's own left_intrinsics.yml, minimal OpenCV-style
// files and ROS camera_info YAML, and names the file and key of whatever is missing or malformed.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <opencv2/calib3d.hpp>
#include <regex>
#include <sstream>

#include "calib/board_detection.h"
#include "calib/intrinsics_calibration.h"
#include "calib/intrinsics_file.h"
#include "core/error.h"

namespace loupe::calib {
namespace {

namespace fs = std::filesystem;

class IntrinsicsFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("loupe_intrfile_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // A run on six exact views of a 9 x 6 board from a known camera, with one failed view.
  static IntrinsicsRun make_run() {
    const cv::Matx33d K(700, 0, 330, 0, 690, 236, 0, 0, 1);
    const std::vector<double> dist{-0.1, 0.02, 0.0005, 0.0002, 0.0};
    BoardSpec spec;
    IntrinsicsRun run;
    run.source = spec.describe();
    run.detection = BoardDetectionOptions{}.describe(spec.detector);
    run.board_size = spec.size;
    run.square_mm = spec.square_mm;
    for (int i = 0; i < 6; ++i) {
      const double a = 2 * CV_PI * i / 6;
      const cv::Vec3d rvec(0.4 * std::cos(a), 0.4 * std::sin(a), 0.1 * i);
      cv::Matx33d R;
      cv::Rodrigues(rvec, R);
      const cv::Vec3d tvec = cv::Vec3d(10 * std::cos(a), 8 * std::sin(a), 420) - R * cv::Vec3d(100, 62.5, 0);
      std::vector<cv::Point2f> uv;
      cv::projectPoints(spec.object_points(), rvec, tvec, cv::Mat(K), dist, uv);
      run.views.push_back({"img" + std::to_string(i) + ".png", spec.object_points(), uv});
    }
    run.failed_views.push_back({"blank.png", "no 9 x 6 chessboard found (findChessboardCorners)"});
    run.options.fix_aspect = false;
    run.calibration = calibrate_intrinsics(run.views, {640, 480}, run.options);
    run.hold_out = hold_out_check(run.views, {640, 480}, run.options);
    return run;
  }

  fs::path path(const std::string& name) const { return dir_ / name; }

  void write_text(const fs::path& file, const std::string& text) const { std::ofstream(file) << text; }

  static std::string read_text(const fs::path& file) {
    std::ifstream in(file);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }

  void expect_load_error(const std::string& yaml, const std::string& expected) const {
    const fs::path file = path("bad.yml");
    write_text(file, yaml);
    try {
      load_intrinsics_yaml(file);
      ADD_FAILURE() << "expected an error for:\n" << yaml;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(file.string() + ": "), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    }
  }

  fs::path dir_;
};

TEST_F(IntrinsicsFileTest, WritesTheCalibrationSampleKeys) {
  const IntrinsicsRun run = make_run();
  const fs::path file = path("sub/cam.yml");  // the folder is created
  write_intrinsics_yaml(file, run);
  for (const auto& e : fs::directory_iterator(file.parent_path())) {
    EXPECT_EQ(e.path().filename(), "cam.yml") << "left behind: " << e.path();
  }
  cv::FileStorage fs(file.string(), cv::FileStorage::READ);
  ASSERT_TRUE(fs.isOpened());
  EXPECT_EQ(static_cast<int>(fs["image_width"]), 640);
  EXPECT_EQ(static_cast<int>(fs["image_height"]), 480);
  EXPECT_EQ(static_cast<int>(fs["board_width"]), 9);
  EXPECT_EQ(static_cast<int>(fs["board_height"]), 6);
  EXPECT_EQ(static_cast<double>(fs["square_size"]), 25.0);
  EXPECT_EQ(static_cast<int>(fs["flags"]), run.calibration.flags);
  EXPECT_EQ(static_cast<int>(fs["nframes"]), 6);
  cv::Mat K, dist, per_view, extrinsics, sd;
  fs["camera_matrix"] >> K;
  fs["distortion_coefficients"] >> dist;
  fs["per_view_reprojection_errors"] >> per_view;
  fs["extrinsic_parameters"] >> extrinsics;
  fs["std_deviations_intrinsics"] >> sd;
  ASSERT_EQ(K.size(), cv::Size(3, 3));
  EXPECT_EQ(K.at<double>(0, 0), run.calibration.camera_matrix(0, 0));
  EXPECT_EQ(dist.total(), 5u);
  EXPECT_EQ(per_view.total(), 6u);
  EXPECT_EQ(extrinsics.size(), cv::Size(6, 6));
  EXPECT_EQ(extrinsics.at<double>(2, 3), run.calibration.tvecs[2][0]);
  EXPECT_EQ(sd.total(), 18u);
  EXPECT_EQ(static_cast<double>(fs["avg_reprojection_error"]), run.calibration.rms_px);
  EXPECT_EQ(static_cast<double>(fs["intrinsics_std_deviations"]["fx"]), run.calibration.std_deviations.fx);
  const cv::FileNode names = fs["view_names"];
  ASSERT_EQ(names.size(), 6u);
  EXPECT_EQ(static_cast<std::string>(names[5]), "img5.png");
  const cv::FileNode failed = fs["failed_views"];
  ASSERT_EQ(failed.size(), 1u);
  EXPECT_EQ(static_cast<std::string>(failed[0]["image"]), "blank.png");
  EXPECT_EQ(static_cast<std::string>(failed[0]["reason"]), "no 9 x 6 chessboard found (findChessboardCorners)");
  EXPECT_EQ(static_cast<double>(fs["hold_out"]["max_px"]), run.hold_out->max_px);
  EXPECT_EQ(fs["hold_out"]["views_b"].size(), 3u);
}

TEST_F(IntrinsicsFileTest, ReadsBackWhatItWrote) {
  const IntrinsicsRun run = make_run();
  write_intrinsics_yaml(path("cam.yml"), run);
  const IntrinsicsFile f = load_intrinsics_yaml(path("cam.yml"));
  EXPECT_EQ(f.image_width, 640);
  EXPECT_EQ(f.image_height, 480);
  EXPECT_EQ(f.avg_reprojection_error, run.calibration.rms_px);
  const PinholeIntrinsics expected = run.calibration.intrinsics();
  EXPECT_EQ(f.intrinsics.fx, expected.fx);
  EXPECT_EQ(f.intrinsics.fy, expected.fy);
  EXPECT_EQ(f.intrinsics.cx, expected.cx);
  EXPECT_EQ(f.intrinsics.cy, expected.cy);
  EXPECT_EQ(f.intrinsics.s, 0.0);
  EXPECT_EQ(f.intrinsics.distortion, expected.distortion);
  // A second write replaces the file whole.
  IntrinsicsRun other = run;
  other.hold_out.reset();
  other.hold_out_skipped = "needs at least 4 views";
  write_intrinsics_yaml(path("cam.yml"), other);
  EXPECT_EQ(read_text(path("cam.yml")).find("hold_out:"), std::string::npos);
  EXPECT_NE(read_text(path("cam.yml")).find("hold_out_skipped"), std::string::npos);
}

TEST_F(IntrinsicsFileTest, ReadsOpenCvsOwnLeftIntrinsics) {
  const fs::path sample = "/usr/share/doc/opencv-doc/examples/data/left_intrinsics.yml";
  if (!fs::exists(sample)) GTEST_SKIP() << "opencv-doc is not installed (" << sample << ")";
  cv::FileStorage fs(sample.string(), cv::FileStorage::READ);
  cv::Mat K, dist;
  fs["camera_matrix"] >> K;
  fs["distortion_coefficients"] >> dist;
  const IntrinsicsFile f = load_intrinsics_yaml(sample);
  EXPECT_EQ(f.image_width, 640);
  EXPECT_EQ(f.image_height, 480);
  EXPECT_EQ(f.intrinsics.fx, K.at<double>(0, 0));
  EXPECT_EQ(f.intrinsics.fy, K.at<double>(1, 1));
  EXPECT_EQ(f.intrinsics.cx, K.at<double>(0, 2));
  EXPECT_EQ(f.intrinsics.cy, K.at<double>(1, 2));
  for (int i = 0; i < 5; ++i) EXPECT_EQ(f.intrinsics.distortion[static_cast<std::size_t>(i)], dist.at<double>(i));
  EXPECT_EQ(f.avg_reprojection_error, static_cast<double>(fs["avg_reprojection_error"]));
}

const char* const kGood = R"(%YAML:1.0
---
image_width: 640
image_height: 480
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 500., 0., 320., 0., 500., 240., 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 5
   cols: 1
   dt: d
   data: [ -0.1, 0.01, 0., 0., 0. ]
avg_reprojection_error: 0.25
)";

std::string replace(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

TEST_F(IntrinsicsFileTest, BadFilesAreErrorsThatNameTheFileAndKey) {
  write_text(path("good.yml"), kGood);
  EXPECT_EQ(load_intrinsics_yaml(path("good.yml")).intrinsics.fx, 500.0);
  expect_load_error(replace(kGood, "image_width: 640\n", ""),
                    "image_width: missing while image_height is given (give both or neither)");
  expect_load_error(replace(kGood, "image_height: 480", "image_height: -4"), "image_height: expected a positive");
  expect_load_error(replace(kGood, "avg_reprojection_error: 0.25", "avg_reprojection_error: -1"),
                    "avg_reprojection_error: must be >= 0");
  expect_load_error(replace(kGood, "camera_matrix: !!opencv-matrix", "camera_matrx: !!opencv-matrix"),
                    "camera_matrix: missing required key");
  expect_load_error(replace(kGood, "rows: 3\n   cols: 3\n   dt: d\n   data: [ 500., 0., 320., 0., 500., 240., 0., 0., 1. ]",
                            "rows: 2\n   cols: 2\n   dt: d\n   data: [ 500., 0., 0., 500. ]"),
                    "camera_matrix: expected a 3x3 matrix, got 2x2");
  expect_load_error(replace(kGood, "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 500., 0., "
                                   "320., 0., 500., 240., 0., 0., 1. ]",
                            "camera_matrix: 500"),
                    "camera_matrix: expected an !!opencv-matrix");
  expect_load_error(replace(kGood, "rows: 5\n   cols: 1\n   dt: d\n   data: [ -0.1, 0.01, 0., 0., 0. ]",
                            "rows: 8\n   cols: 1\n   dt: d\n   data: [ -0.1, 0.01, 0., 0., 0., 0.3, 0., 0. ]"),
                    "distortion_coefficients: k4 = 0.3");
  expect_load_error(replace(kGood, "rows: 5\n   cols: 1\n   dt: d\n   data: [ -0.1, 0.01, 0., 0., 0. ]",
                            "rows: 3\n   cols: 1\n   dt: d\n   data: [ -0.1, 0.01, 0. ]"),
                    "distortion_coefficients: expected a vector of 4, 5, 8, 12 or 14 terms, got 3x1");
  // Eight terms with k4-k6 = 0 (a rational-model file that did not use them) are fine.
  write_text(path("eight.yml"), replace(kGood, "rows: 5\n   cols: 1\n   dt: d\n   data: [ -0.1, 0.01, 0., 0., 0. ]",
                                        "rows: 8\n   cols: 1\n   dt: d\n   data: [ -0.1, 0.01, 0., 0., 0.02, 0., 0., 0. ]"));
  EXPECT_EQ(load_intrinsics_yaml(path("eight.yml")).intrinsics.distortion[4], 0.02);
  expect_load_error("%YAML:1.0\n---\nthis: [is not: closed", "not a valid OpenCV FileStorage file");
  // Found by fuzzing (tests/fuzz/): a top level that is not a map made OpenCV assert.
  expect_load_error("%YAML:1.0\n---\n- 1\n- 2\n", "expected keys (key: value) at the top level");
  // Without OpenCV's header a file is read as ROS camera_info YAML, whose errors give the line.
  expect_load_error("this: [is not: closed", "line 1: cannot read as ROS camera_info YAML");
  try {
    load_intrinsics_yaml(path("nowhere.yml"));
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), path("nowhere.yml").string() + ": no such file");
  }
}

TEST_F(IntrinsicsFileTest, AMinimalOpenCvStyleFileLoads) {
  // image_width, image_height, camera_matrix and distortion_coefficients only: no
  // avg_reprojection_error, as a hand-made file or another tool's may be.
  write_text(path("minimal.yml"), replace(kGood, "avg_reprojection_error: 0.25\n", ""));
  const IntrinsicsFile f = load_intrinsics_yaml(path("minimal.yml"));
  EXPECT_EQ(f.image_width, 640);
  EXPECT_EQ(f.image_height, 480);
  EXPECT_FALSE(f.avg_reprojection_error.has_value());
  EXPECT_EQ(f.intrinsics.fx, 500.0);
  EXPECT_EQ(f.intrinsics.cy, 240.0);
  EXPECT_EQ(f.intrinsics.distortion[0], -0.1);
  EXPECT_EQ(f.intrinsics.distortion[1], 0.01);
  EXPECT_TRUE(f.camera_name.empty());
  // The camera model alone: no image size either.
  write_text(path("model.yml"), replace(replace(kGood, "image_width: 640\n", ""), "image_height: 480\n", ""));
  const IntrinsicsFile m = load_intrinsics_yaml(path("model.yml"));
  EXPECT_FALSE(m.image_width.has_value());
  EXPECT_FALSE(m.image_height.has_value());
  EXPECT_EQ(m.avg_reprojection_error, 0.25);
  expect_load_error(replace(kGood, "distortion_coefficients: !!opencv-matrix\n   rows: 5\n   cols: 1\n   dt: d\n   data: "
                                   "[ -0.1, 0.01, 0., 0., 0. ]",
                            "distortion_coefficients: 0"),
                    "distortion_coefficients: expected an !!opencv-matrix");
}

PinholeIntrinsics sample_intrinsics() {
  PinholeIntrinsics in;
  in.fx = 2431.123456789012;
  in.fy = 2429.87654321;
  in.s = 0.25;
  in.cx = 1223.4567;
  in.cy = 1025.5;
  in.distortion = {-0.0812345678901, 0.123e-2, 1.5e-5, -2.25e-4, 0.3};
  return in;
}

TEST_F(IntrinsicsFileTest, RosCameraInfoRoundTrip) {
  const PinholeIntrinsics in = sample_intrinsics();
  write_ros_camera_info_yaml(path("ros/cam.yaml"), "left_scope", in, {2448, 2050});
  for (const auto& e : fs::directory_iterator(path("ros"))) {
    EXPECT_EQ(e.path().filename(), "cam.yaml") << "left behind: " << e.path();
  }
  const std::string text = read_text(path("ros/cam.yaml"));
  EXPECT_EQ(text.rfind("image_width: 2448\nimage_height: 2050\ncamera_name: left_scope\ncamera_matrix:\n  rows: 3\n"
                       "  cols: 3\n  data: [2431.123456789012, 0.25, 1223.4567, 0, 2429.87654321, 1025.5, 0, 0, 1]\n"
                       "distortion_model: plumb_bob\n",
                       0),
            0u)
      << text;
  EXPECT_NE(text.find("projection_matrix:\n  rows: 3\n  cols: 4\n  data: [2431.123456789012, 0.25, 1223.4567, 0, 0, "
                      "2429.87654321, 1025.5, 0, 0, 0, 1, 0]\n"),
            std::string::npos)
      << text;
  const IntrinsicsFile f = load_intrinsics_yaml(path("ros/cam.yaml"));
  EXPECT_EQ(f.camera_name, "left_scope");
  EXPECT_EQ(f.image_width, 2448);
  EXPECT_EQ(f.image_height, 2050);
  EXPECT_FALSE(f.avg_reprojection_error.has_value());
  EXPECT_EQ(f.intrinsics.fx, in.fx);  // exactly: the shortest text that reads back the same
  EXPECT_EQ(f.intrinsics.fy, in.fy);
  EXPECT_EQ(f.intrinsics.s, in.s);
  EXPECT_EQ(f.intrinsics.cx, in.cx);
  EXPECT_EQ(f.intrinsics.cy, in.cy);
  EXPECT_EQ(f.intrinsics.distortion, in.distortion);

  EXPECT_THROW(write_ros_camera_info_yaml(path("bad.yaml"), "my camera", in, {2448, 2050}), Error);
  EXPECT_THROW(write_ros_camera_info_yaml(path("bad.yaml"), "cam", in, {0, 2050}), Error);
  PinholeIntrinsics nan = in;
  nan.cx = std::nan("");
  EXPECT_THROW(write_ros_camera_info_yaml(path("bad.yaml"), "cam", nan, {2448, 2050}), Error);
  EXPECT_FALSE(fs::exists(path("bad.yaml")));
}

// As ROS camera_calibration's calibrator writes ost.yaml (numpy's layout of the matrices).
const char* const kRosFile = R"(image_width: 640
image_height: 480
camera_name: narrow_stereo
camera_matrix:
  rows: 3
  cols: 3
  data: [ 423.39327,    0.     ,  321.14868,
            0.     ,  423.49298,  236.5853 ,
            0.     ,    0.     ,    1.     ]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.313006, 0.083215, 0.000486, -0.000319, 0.000000]
rectification_matrix:
  rows: 3
  cols: 3
  data: [ 1.,  0.,  0.,
          0.,  1.,  0.,
          0.,  0.,  1.]
projection_matrix:
  rows: 3
  cols: 4
  data: [ 322.98282,    0.     ,  321.51816,    0.     ,
            0.     ,  378.02426,  239.86186,    0.     ,
            0.     ,    0.     ,    1.     ,    0.     ]
)";

TEST_F(IntrinsicsFileTest, ReadsRosCalibratorOutput) {
  // cv::FileStorage itself refuses this file (no %YAML:1.0 first line): hence our own reader.
  write_text(path("ost.yaml"), kRosFile);
  EXPECT_THROW(cv::FileStorage(path("ost.yaml").string(), cv::FileStorage::READ), cv::Exception);
  const IntrinsicsFile f = load_intrinsics_yaml(path("ost.yaml"));
  EXPECT_EQ(f.camera_name, "narrow_stereo");
  EXPECT_EQ(f.image_width, 640);
  EXPECT_EQ(f.image_height, 480);
  EXPECT_EQ(f.intrinsics.fx, 423.39327);
  EXPECT_EQ(f.intrinsics.fy, 423.49298);
  EXPECT_EQ(f.intrinsics.cx, 321.14868);
  EXPECT_EQ(f.intrinsics.cy, 236.5853);
  EXPECT_EQ(f.intrinsics.s, 0.0);
  const std::array<double, 5> d{-0.313006, 0.083215, 0.000486, -0.000319, 0.0};
  EXPECT_EQ(f.intrinsics.distortion, d);

  // Older files have no distortion_model (plumb_bob, as ROS assumes); comments, a document start
  // and PyYAML's block sequences (at the key's indentation) are YAML ROS tools also read.
  std::string older = replace(kRosFile, "distortion_model: plumb_bob\n", "");
  older = replace(older, "image_width: 640\n", "# written by hand\n---\nimage_width: 640   # px\n");
  older = replace(older, "  data: [-0.313006, 0.083215, 0.000486, -0.000319, 0.000000]\n",
                  "  data:\n  - -0.313006\n  - 0.083215\n  - 0.000486\n  - -0.000319\n  - 0.0\n");
  older = replace(older, "camera_name: narrow_stereo", "camera_name: 'scope #1'");
  write_text(path("older.yaml"), older);
  const IntrinsicsFile g = load_intrinsics_yaml(path("older.yaml"));
  EXPECT_EQ(g.camera_name, "scope #1");
  EXPECT_EQ(g.intrinsics.distortion, d);
  EXPECT_EQ(g.intrinsics.fx, 423.39327);

  // A byte order mark (some editors write one) is not part of the first key.
  write_text(path("bom.yaml"), std::string("\xEF\xBB\xBF") + kRosFile);
  EXPECT_EQ(load_intrinsics_yaml(path("bom.yaml")).image_width, 640);

  // The same matrices in a file with OpenCV's header are read by cv::FileStorage.
  write_text(path("headed.yml"), std::string("%YAML:1.0\n---\n") + kRosFile);
  const IntrinsicsFile h = load_intrinsics_yaml(path("headed.yml"));
  EXPECT_EQ(h.intrinsics.fy, 423.49298);
  EXPECT_EQ(h.intrinsics.distortion, d);
  EXPECT_EQ(h.camera_name, "narrow_stereo");
}

TEST_F(IntrinsicsFileTest, RosFileErrorsNameTheFileKeyAndLine) {
  // Fisheye (and any model but plumb_bob) is refused even with five terms.
  expect_load_error(replace(kRosFile, "distortion_model: plumb_bob", "distortion_model: equidistant"),
                    "distortion_model: 'equidistant' is not supported (plumb_bob, or rational_polynomial");
  expect_load_error(replace(kRosFile, "distortion_model: plumb_bob", "distortion_model: equidistant"), "(line 10)");
  expect_load_error(replace(kRosFile, "distortion_model: plumb_bob", "distortion_model: rational_polynomial"),
                    "distortion_coefficients: distortion_model rational_polynomial has 8 terms, got 1x5 (line 11)");
  expect_load_error(replace(kRosFile, "  data: [-0.313006, 0.083215, 0.000486, -0.000319, 0.000000]",
                            "  data: [-0.313006, 0.083215, 0.000486, -0.000319]"),
                    "distortion_coefficients: data has 4 numbers, rows x cols = 1 x 5 needs 5 (line 11)");
  expect_load_error(replace(kRosFile, "423.49298", "4x3.49298"),
                    "camera_matrix: data: expected a number, got '4x3.49298' (line 4)");
  expect_load_error(replace(kRosFile, "  rows: 3\n  cols: 4", "  rows: 4\n  cols: 3"),
                    "projection_matrix: expected a 3x4 matrix, got 4x3 (line 21)");
  expect_load_error(replace(kRosFile, "image_height: 480\n", ""), "image_height: missing while image_width is given");
  expect_load_error(replace(kRosFile, "image_width: 640", "image_width: 640.5"),
                    "image_width: expected an integer, got '640.5' (line 1)");
  expect_load_error(replace(kRosFile, "camera_matrix:\n", "camera_matrix: 5\n  x:\n"),
                    "line 5: cannot read as ROS camera_info YAML (an OpenCV FileStorage file starts with "
                    "%YAML:1.0): unexpected indentation");
  expect_load_error(replace(kRosFile, "camera_matrix:\n  rows: 3", "camera_matrix:\n  rows: 3\n  rows: 3"),
                    "line 6: cannot read as ROS camera_info YAML (an OpenCV FileStorage file starts with "
                    "%YAML:1.0): duplicate key 'rows' (first on line 5)");
  expect_load_error(replace(kRosFile, "  cols: 5\n", "\tcols: 5\n"), "line 13: cannot read as ROS camera_info YAML");
  expect_load_error(replace(kRosFile, "camera_matrix:\n  rows: 3\n  cols: 3\n  data: [ 423.39327,    0.     ,  321.14868,\n"
                                      "            0.     ,  423.49298,  236.5853 ,\n"
                                      "            0.     ,    0.     ,    1.     ]\n",
                            ""),
                    "camera_matrix: missing required key");
  expect_load_error("camera_matrix: !!opencv-matrix\n  rows: 3\n", "YAML tags, anchors and aliases are not supported");
  expect_load_error("", "line 1: cannot read as ROS camera_info YAML (an OpenCV FileStorage file starts with "
                        "%YAML:1.0): the file is empty");
}

}  // namespace
}  // namespace loupe::calib
