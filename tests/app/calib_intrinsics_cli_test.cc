// `loupe calib intrinsics` as a user runs it: on OpenCV's sample chessboard images (opencv-doc)
// with a blank image among them (listed with its reason), on a points file of synthetic
// correspondences from a known camera, and the errors for bad input.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <regex>

#include "app/run_loupe.h"
#include "calib/intrinsics_file.h"

namespace loupe {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing::CommandResult;
using testing::run_loupe;

const fs::path kSampleDir = "/usr/share/doc/opencv-doc/examples/data";

class CalibIntrinsicsCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("loupe_intrcli_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

TEST_F(CalibIntrinsicsCli, CalibratesTheOpenCvSampleImagesAndListsAFailedView) {
  if (!fs::exists(kSampleDir / "left_intrinsics.yml")) GTEST_SKIP() << "opencv-doc is not installed";
  fs::create_directories(path("images"));
  int copied = 0;
  for (const auto& e : fs::directory_iterator(kSampleDir)) {
    if (std::regex_match(e.path().filename().string(), std::regex("left[0-9][0-9]\\.jpg"))) {
      fs::copy_file(e.path(), dir_ / "images" / e.path().filename());
      ++copied;
    }
  }
  ASSERT_EQ(copied, 13);
  cv::imwrite(path("images/left99_blank.png"), cv::Mat(480, 640, CV_8U, cv::Scalar(128)));
  const CommandResult r = run_loupe("calib intrinsics --images '" + path("images") + "/left*' --board 9x6 "
                                    "--square-mm 25 --fix-aspect --out " + path("cam.yml") + " --report " +
                                    path("report"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("views: 13 used, 1 failed"));
  EXPECT_THAT(r.output, HasSubstr("left99_blank.png: view not used: no 9 x 6 chessboard found"));
  EXPECT_THAT(r.output, HasSubstr("hold-out (even vs odd views): max"));
  cv::FileStorage expected((kSampleDir / "left_intrinsics.yml").string(), cv::FileStorage::READ);
  cv::Mat K;
  expected["camera_matrix"] >> K;
  const calib::IntrinsicsFile f = calib::load_intrinsics_yaml(path("cam.yml"));
  EXPECT_NEAR(f.intrinsics.fx, K.at<double>(0, 0), 0.005 * K.at<double>(0, 0));
  EXPECT_NEAR(f.intrinsics.cx, K.at<double>(0, 2), 1.0);
  EXPECT_NEAR(f.intrinsics.cy, K.at<double>(1, 2), 1.0);
  EXPECT_LE(f.avg_reprojection_error, static_cast<double>(expected["avg_reprojection_error"]) + 0.02);
  cv::FileStorage ours(path("cam.yml"), cv::FileStorage::READ);
  EXPECT_EQ(static_cast<int>(ours["flags"]), 2);
  EXPECT_EQ(static_cast<std::string>(ours["failed_views"][0]["image"]), path("images/left99_blank.png"));
  for (const char* name : {"report.html", "report.json", "residuals.png", "coverage.png", "per_view_errors.csv"}) {
    EXPECT_TRUE(fs::is_regular_file(dir_ / "report" / name)) << name;
  }
}

// A known camera seen in six views of a 7 x 5 grid of 10 mm, written as a points file.
void write_points(const fs::path& file) {
  const cv::Matx33d K(1200, 0, 512, 0, 1200, 384, 0, 0, 1);
  const std::vector<double> dist{-0.05, 0.01, 0, 0, 0};
  std::vector<cv::Point3d> grid;
  for (int r = 0; r < 5; ++r) {
    for (int c = 0; c < 7; ++c) grid.emplace_back(10.0 * c, 10.0 * r, 0.0);
  }
  nlohmann::json j;
  j["image_size"] = {1024, 768};
  for (int i = 0; i < 6; ++i) {
    const double a = 2 * CV_PI * i / 6;
    const cv::Vec3d rvec(0.4 * std::cos(a), 0.4 * std::sin(a), 0.05 * i);
    cv::Matx33d R;
    cv::Rodrigues(rvec, R);
    const cv::Vec3d tvec = cv::Vec3d(8 * std::cos(a), 6 * std::sin(a), 200) - R * cv::Vec3d(30, 20, 0);
    std::vector<cv::Point2d> uv;
    cv::projectPoints(grid, rvec, tvec, cv::Mat(K), dist, uv);
    nlohmann::json view;
    for (std::size_t k = 0; k < grid.size(); ++k) {
      view["object_points"].push_back({grid[k].x, grid[k].y, grid[k].z});
      view["image_points"].push_back({uv[k].x, uv[k].y});
    }
    j["views"].push_back(view);
  }
  std::ofstream(file) << j.dump(1);
}

TEST_F(CalibIntrinsicsCli, CalibratesFromAPointsFile) {
  write_points(path("points.json"));
  const CommandResult r = run_loupe("calib intrinsics --points " + path("points.json") + " --zero-tangent "
                                    "--radial-terms 2 --out " + path("cam.yml"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("views: 6 used, 0 failed"));
  EXPECT_THAT(r.output, HasSubstr("wrote " + path("cam.yml")));
  const calib::IntrinsicsFile f = calib::load_intrinsics_yaml(path("cam.yml"));
  EXPECT_EQ(f.image_width, 1024);
  EXPECT_EQ(f.image_height, 768);
  // Exact to the float precision of the image points (~3e-5 px at 1000 px).
  EXPECT_NEAR(f.intrinsics.fx, 1200, 5e-3);
  EXPECT_NEAR(f.intrinsics.fy, 1200, 5e-3);
  EXPECT_NEAR(f.intrinsics.cx, 512, 5e-3);
  EXPECT_NEAR(f.intrinsics.cy, 384, 5e-3);
  EXPECT_NEAR(f.intrinsics.distortion[0], -0.05, 1e-5);
  EXPECT_NEAR(f.intrinsics.distortion[1], 0.01, 1e-4);
  EXPECT_EQ(f.intrinsics.distortion[2], 0.0);
  EXPECT_EQ(f.intrinsics.distortion[4], 0.0);
  EXPECT_LT(f.avg_reprojection_error, 1e-4);
  cv::FileStorage fs(path("cam.yml"), cv::FileStorage::READ);
  EXPECT_EQ(static_cast<int>(fs["board_width"]), 0);
  EXPECT_EQ(static_cast<int>(fs["flags"]), cv::CALIB_ZERO_TANGENT_DIST | cv::CALIB_FIX_K3);
}

TEST_F(CalibIntrinsicsCli, BadInputIsAnErrorThatNamesIt) {
  CommandResult r = run_loupe("calib intrinsics --points " + path("nowhere.json") + " --out " + path("o.yml"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr(path("nowhere.json") + ": cannot open file"));

  std::ofstream(path("bad.json")) << R"({"image_size": [640, 480], "views": [{"object_points": [[0,0,0],[1,0,0],[0,1,0],[1,1,0]], "image_points": [[0,0],[1,0],[0,1],[1,1,5]]}]})";
  r = run_loupe("calib intrinsics --points " + path("bad.json") + " --out " + path("o.yml"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr(path("bad.json") + ": views[0].image_points[3]: expected 2 numbers, got 3"));

  r = run_loupe("calib intrinsics --images '" + path("none") + "/*.png' --board 9x6 --square-mm 25 --out " +
                path("o.yml"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr(path("none") + "/*.png\": no such file"));

  cv::imwrite(path("blank.png"), cv::Mat(48, 64, CV_8U, cv::Scalar(0)));
  r = run_loupe("calib intrinsics --images " + path("blank.png") + " --board 9-6 --square-mm 25 --out " + path("o.yml"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("--board \"9-6\": expected WIDTHxHEIGHT"));

  r = run_loupe("calib intrinsics --images " + path("blank.png") + " --board 9x6 --square-mm 25 --out " + path("o.yml"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("blank.png: view not used: no 9 x 6 chessboard found"));
  EXPECT_THAT(r.output, HasSubstr("the board was found in none of the 1 images"));
  EXPECT_FALSE(fs::exists(path("o.yml")));

  r = run_loupe("calib intrinsics --images " + path("blank.png") + " --out " + path("o.yml"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("--images needs --board"));

  r = run_loupe("calib intrinsics --out " + path("o.yml"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("give either --images GLOB"));

  write_points(path("points.json"));
  r = run_loupe("calib intrinsics --points " + path("points.json") + " --radial-terms 4 --out " + path("o.yml"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.output, HasSubstr("--radial-terms"));
  EXPECT_FALSE(fs::exists(path("o.yml")));
}

}  // namespace
}  // namespace loupe
