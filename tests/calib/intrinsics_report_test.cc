// The intrinsics report folder: every file is there, the images are real plots of the run's size,
// report.json lists the views (failed ones with their reason), the hold-out and the files, and
// report.html is self-contained (the images embedded).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <sstream>

#include "calib/board_detection.h"
#include "calib/intrinsics_calibration.h"
#include "calib/intrinsics_report.h"

namespace loupe::calib {
namespace {

namespace fs = std::filesystem;

IntrinsicsRun noisy_run(int views, cv::Size image_size) {
  const cv::Matx33d K(900, 0, image_size.width / 2.0, 0, 900, image_size.height / 2.0, 0, 0, 1);
  const std::vector<double> dist{-0.15, 0.03, 0, 0, 0};
  BoardSpec spec;
  IntrinsicsRun run;
  run.source = spec.describe();
  run.board_size = spec.size;
  run.square_mm = spec.square_mm;
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, 0.2);
  for (int i = 0; i < views; ++i) {
    const double a = 2 * CV_PI * i / views;
    const cv::Vec3d rvec(0.35 * std::cos(a), 0.35 * std::sin(a), 0.2 * std::sin(a));
    cv::Matx33d R;
    cv::Rodrigues(rvec, R);
    const cv::Vec3d tvec = cv::Vec3d(60 * std::cos(2 * a), 40 * std::sin(2 * a), 450) - R * cv::Vec3d(100, 62.5, 0);
    std::vector<cv::Point2f> uv;
    cv::projectPoints(spec.object_points(), rvec, tvec, cv::Mat(K), dist, uv);
    for (cv::Point2f& p : uv) p += cv::Point2f(static_cast<float>(noise(rng)), static_cast<float>(noise(rng)));
    run.views.push_back({"view" + std::to_string(i) + ".png", spec.object_points(), uv});
  }
  run.failed_views.push_back({"dark.png", "no 9 x 6 chessboard found (findChessboardCorners)"});
  run.calibration = calibrate_intrinsics(run.views, image_size, run.options);
  run.hold_out = hold_out_check(run.views, image_size, run.options);
  return run;
}

std::string read_text(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(IntrinsicsReport, WritesEveryFileOfTheFolder) {
  const fs::path dir = fs::temp_directory_path() / ("loupe_intrreport_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const IntrinsicsRun run = noisy_run(8, {800, 600});
  const cv::Mat background(600, 800, CV_8U, cv::Scalar(90));
  const IntrinsicsReportFiles files = write_intrinsics_report(dir / "report", run, background);
  for (const fs::path& f : {files.per_view_csv, files.per_view_plot, files.residual_plot, files.coverage, files.json,
                            files.html}) {
    EXPECT_TRUE(fs::is_regular_file(f)) << f;
  }
  const cv::Mat coverage = cv::imread(files.coverage.string());
  EXPECT_EQ(coverage.size(), cv::Size(800, 600));
  const cv::Mat residuals = cv::imread(files.residual_plot.string());
  ASSERT_FALSE(residuals.empty());
  // The scatter holds coloured points, not just axes and text.
  std::vector<cv::Mat> ch;
  cv::split(residuals, ch);
  cv::Mat colourful = (cv::abs(ch[0] - ch[1]) > 60) | (cv::abs(ch[1] - ch[2]) > 60);
  EXPECT_GT(cv::countNonZero(colourful), 8 * 54);
  EXPECT_FALSE(cv::imread(files.per_view_plot.string()).empty());

  const nlohmann::json j = nlohmann::json::parse(read_text(files.json));
  EXPECT_EQ(j["views"].size(), 8u);
  EXPECT_EQ(j["failed_views"][0]["name"], "dark.png");
  EXPECT_EQ(j["failed_views"][0]["reason"], "no 9 x 6 chessboard found (findChessboardCorners)");
  EXPECT_NEAR(j["avg_reprojection_error_px"].get<double>(), run.calibration.rms_px, 1e-12);
  EXPECT_NEAR(j["hold_out"]["max_px"].get<double>(), run.hold_out->max_px, 1e-12);
  EXPECT_GT(j["coverage_fraction"].get<double>(), 0.2);
  EXPECT_LE(j["coverage_fraction"].get<double>(), 1.0);
  EXPECT_EQ(j["files"]["coverage"], "coverage.png");

  const std::string csv = read_text(files.per_view_csv);
  EXPECT_NE(csv.find("index,name,points,rms_px,max_px,status"), std::string::npos);
  EXPECT_NE(csv.find("7,view7.png,54,"), std::string::npos) << csv;
  EXPECT_NE(csv.find("dark.png,0,,,failed: no 9 x 6 chessboard found"), std::string::npos) << csv;

  const std::string html = read_text(files.html);
  EXPECT_NE(html.find("data:image/png;base64,iVBORw0KGgo"), std::string::npos);  // embedded PNGs
  EXPECT_NE(html.find("dark.png"), std::string::npos);
  EXPECT_EQ(html.find("src=\"coverage.png\""), std::string::npos);
  fs::remove_all(dir);
}

TEST(IntrinsicsReport, LargeImagesGiveAScaledCoverageMap) {
  const IntrinsicsRun run = noisy_run(5, {2448, 2050});
  const cv::Mat coverage = draw_coverage(run);
  EXPECT_EQ(coverage.cols, 1024);
  EXPECT_EQ(coverage.rows, static_cast<int>(std::lround(2050 * 1024.0 / 2448)));
}

}  // namespace
}  // namespace loupe::calib
