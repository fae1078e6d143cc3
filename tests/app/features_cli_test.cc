// `loupe features lines` as a user runs it: on a synthetic Gaussian edge with a known sub-pixel
// position, on a real photograph (OpenCV's sample building.jpg, when opencv-doc is installed),
// and on bad input (missing image, malformed or outside roi, an image without lines).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <opencv2/imgcodecs.hpp>

#include "app/run_loupe.h"
#include "tracking/synthetic_edges.h"

namespace loupe {
namespace {

namespace fs = std::filesystem;
constexpr double kDeg = std::numbers::pi / 180.0;

class FeaturesCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("loupe_features_cli_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  static nlohmann::json read_json(const std::string& file) {
    std::ifstream in(file);
    return nlohmann::json::parse(in);
  }
  fs::path dir_;
};

// An edge at 23.4 deg through (160.37, 121.81), bright on the normal's side.
Line2d edge_truth() {
  const double phi = 23.4 * kDeg;
  const Eigen::Vector2d p(160.37, 121.81);
  return Line2d::through_points(p, p + Eigen::Vector2d(std::cos(phi), std::sin(phi)));
}

TEST_F(FeaturesCli, WritesTheSubPixelLineOfASyntheticEdge) {
  const Line2d truth = edge_truth();
  ASSERT_TRUE(cv::imwrite(path("edge.png"), loupe::testing::make_edge_image(truth)));
  const auto r = loupe::testing::run_loupe("features lines --image " + path("edge.png") +
                                           " --expect-angle-deg 25 --tolerance-deg 5 --out " + path("lines.json"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = read_json(path("lines.json"));
  ASSERT_EQ(j["lines"].size(), 1u) << j.dump(2);
  const auto& l = j["lines"][0];
  const double a = l["A"], b = l["B"], c = l["C"];
  EXPECT_NEAR(a * a + b * b, 1.0, 1e-9);
  // Same orientation as the expected angle (25 deg), within 0.01 deg and 0.05 px of the truth.
  EXPECT_NEAR(std::atan2(-a, b) / kDeg, 23.4, 0.01);
  EXPECT_NEAR(double(l["angle_deg"]), 23.4, 0.01);
  for (const char* end : {"p1", "p2"}) {
    const Eigen::Vector2d p(l[end][0], l[end][1]);
    EXPECT_NEAR(a * p.x() + b * p.y() + c, 0.0, 1e-6);
    EXPECT_LT(std::abs(truth.signed_distance(p)), 0.05) << end;
  }
  EXPECT_GT(double(l["confidence"]), 0.5);
  EXPECT_LE(double(l["confidence"]), 1.0);
  EXPECT_FALSE(j.contains("failure"));
}

TEST_F(FeaturesCli, SearchesTheRoiOnly) {
  const Line2d truth = edge_truth();
  ASSERT_TRUE(cv::imwrite(path("edge.png"), loupe::testing::make_edge_image(truth)));
  // A roi the edge does not cross: no line, non-zero exit, the reason in the JSON too.
  const auto none = loupe::testing::run_loupe("features lines --image " + path("edge.png") +
                                              " --roi 250,0,60,60 --out " + path("none.json"));
  EXPECT_NE(none.exit_code, 0);
  EXPECT_NE(none.output.find("roi (250, 0, 60, 60)"), std::string::npos) << none.output;
  EXPECT_TRUE(read_json(path("none.json"))["lines"].empty());
  EXPECT_TRUE(read_json(path("none.json")).contains("failure"));
  const auto r = loupe::testing::run_loupe("features lines --image " + path("edge.png") +
                                           " --roi 100,60,120,120 --out " + path("roi.json"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = read_json(path("roi.json"));
  ASSERT_FALSE(j["lines"].empty()) << j.dump(2);
  const auto& l = j["lines"][0];
  for (const char* end : {"p1", "p2"}) {
    const Eigen::Vector2d p(l[end][0], l[end][1]);
    EXPECT_GE(p.x(), 99.0);
    EXPECT_LE(p.x(), 221.0);
    EXPECT_LT(std::abs(truth.signed_distance(p)), 0.05);
  }
}

TEST_F(FeaturesCli, FindsLinesInARealPhotograph) {
  const fs::path building = "/usr/share/doc/opencv-doc/examples/data/building.jpg";
  if (!fs::exists(building)) GTEST_SKIP() << building << " not installed (Debian package opencv-doc)";
  const auto r = loupe::testing::run_loupe("features lines --image " + building.string() +
                                           " --max-lines 20 --out " + path("building.json"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = read_json(path("building.json"));
  ASSERT_GE(j["lines"].size(), 10u);
  EXPECT_LE(j["lines"].size(), 20u);
  for (const auto& l : j["lines"]) {
    const double a = l["A"], b = l["B"], c = l["C"];
    EXPECT_NEAR(a * a + b * b, 1.0, 1e-9);
    const double angle = std::atan2(-a, b) / kDeg;
    EXPECT_GT(angle, -90.0);
    EXPECT_LE(angle, 90.0);
    const Eigen::Vector2d p1(l["p1"][0], l["p1"][1]), p2(l["p2"][0], l["p2"][1]);
    EXPECT_NEAR(a * p1.x() + b * p1.y() + c, 0.0, 1e-6);
    EXPECT_GE((p2 - p1).norm(), 25.0);
    EXPECT_GE(double(l["confidence"]), 0.0);
    EXPECT_LE(double(l["confidence"]), 1.0);
  }
  // The strongest first: the facade's long roof and floor lines (the first is about 780 px).
  const auto& first = j["lines"][0];
  EXPECT_GT(std::hypot(double(first["p2"][0]) - double(first["p1"][0]), double(first["p2"][1]) - double(first["p1"][1])),
            300.0);
  // With an expected angle only lines within the tolerance come back.
  const auto v = loupe::testing::run_loupe("features lines --image " + building.string() +
                                           " --expect-angle-deg 90 --tolerance-deg 3 --out " + path("v.json"));
  ASSERT_EQ(v.exit_code, 0) << v.output;
  const nlohmann::json vj = read_json(path("v.json"));
  for (const auto& l : vj["lines"]) {
    const double angle = std::atan2(-double(l["A"]), double(l["B"])) / kDeg;
    EXPECT_LT(std::abs(std::remainder(angle - 90.0, 180.0)), 3.05) << angle;
  }
}

TEST_F(FeaturesCli, BadInputNamesWhatIsWrong) {
  const auto missing = loupe::testing::run_loupe("features lines --image " + path("nope.png") + " --out " +
                                                 path("x.json"));
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.output.find("--image " + path("nope.png")), std::string::npos) << missing.output;
  EXPECT_FALSE(fs::exists(path("x.json")));

  ASSERT_TRUE(cv::imwrite(path("edge.png"), loupe::testing::make_edge_image(edge_truth())));
  for (const std::string roi : {"1,2,3", "a,b,c,d", "0,0,-5,10", "1,2,3,4,5"}) {
    const auto bad = loupe::testing::run_loupe("features lines --image " + path("edge.png") + " --roi " + roi +
                                               " --out " + path("x.json"));
    EXPECT_NE(bad.exit_code, 0) << roi;
    EXPECT_NE(bad.output.find("--roi '" + roi + "'"), std::string::npos) << bad.output;
  }
  const auto outside = loupe::testing::run_loupe("features lines --image " + path("edge.png") +
                                                 " --roi 500,500,10,10 --out " + path("x.json"));
  EXPECT_NE(outside.exit_code, 0);
  EXPECT_NE(outside.output.find("--roi 500,500,10,10: lies outside the 320 x 240 image"), std::string::npos)
      << outside.output;
  const auto tolerance = loupe::testing::run_loupe("features lines --image " + path("edge.png") +
                                                   " --expect-angle-deg 20 --tolerance-deg 0 --out " + path("x.json"));
  EXPECT_NE(tolerance.exit_code, 0);
  EXPECT_NE(tolerance.output.find("--tolerance-deg"), std::string::npos) << tolerance.output;
  const auto no_out = loupe::testing::run_loupe("features lines --image " + path("edge.png"));
  EXPECT_NE(no_out.exit_code, 0);
  EXPECT_NE(no_out.output.find("--out"), std::string::npos) << no_out.output;

  // An image without edges: a reason, and a non-zero exit.
  ASSERT_TRUE(cv::imwrite(path("flat.png"), cv::Mat(100, 100, CV_8U, cv::Scalar(128))));
  const auto flat = loupe::testing::run_loupe("features lines --image " + path("flat.png") + " --out " +
                                              path("flat.json"));
  EXPECT_NE(flat.exit_code, 0);
  EXPECT_NE(flat.output.find("no edges"), std::string::npos) << flat.output;
}

}  // namespace
}  // namespace loupe
