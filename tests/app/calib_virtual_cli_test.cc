// `loupe calib virtual` as a user runs it: a good pairs file (with and without --init, with
// --refine-full) and bad ones (fewer than 4 pairs, a degenerate segment, malformed JSON, a missing
// intrinsics file), each failing with a non-zero exit and a message naming the problem.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "app/run_loupe.h"
#include "calib/intrinsics_file.h"
#include "calib/line_pairs.h"
#include "calib/virtual_line_model.h"
#include "core/units.h"

namespace loupe {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

class CalibVirtualCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("loupe_calib_virtual_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
    // The step-1 intrinsics, as `loupe calib intrinsics` writes them (OpenCV sample keys).
    cv::FileStorage fsw((dir_ / "k.yml").string(), cv::FileStorage::WRITE);
    fsw << "image_width" << 2448 << "image_height" << 2050;
    fsw << "camera_matrix" << (cv::Mat_<double>(3, 3) << 15000, 0, 1231.7, 0, 15010, 1018.2, 0, 0, 1);
    fsw << "distortion_coefficients" << (cv::Mat_<double>(5, 1) << 0, 0, 0, 0, 0);
    fsw << "avg_reprojection_error" << 0.2;
    fsw.release();
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Block and rod edges seen by a CCD-3-like camera (45 deg down, 60 mm away), noise-free.
  calib::LinePairSet pairs() const {
    calib::VirtualPsi psi;
    psi.eye = {0.4518, -63.395, 42.381};
    psi.alpha = deg_to_rad(45.2);
    psi.beta = deg_to_rad(0.1);
    psi.gamma = deg_to_rad(-0.1);
    psi.alpha_x = 15030;
    psi.alpha_y = 15040;
    const Eigen::Vector3d o(0.0, -20.0, 0.04419);
    const std::vector<std::array<Eigen::Vector3d, 2>> segs = {
        {o + Eigen::Vector3d(-3, 1, -1), o + Eigen::Vector3d(-1.2, 1, -1)},
        {o + Eigen::Vector3d(-3, 1, -4), o + Eigen::Vector3d(3, 1, -4)},
        {o + Eigen::Vector3d(-3, 1, -4), o + Eigen::Vector3d(-3, 1, -1)},
        {o + Eigen::Vector3d(3, 1, -4), o + Eigen::Vector3d(3, 1, -1)},
        {o + Eigen::Vector3d(-3, 1, -1), o + Eigen::Vector3d(-3, 9, -1)},
        {o + Eigen::Vector3d(3, 1, -1), o + Eigen::Vector3d(3, 9, -1)},
        {o + Eigen::Vector3d(-1, 0, 0), o + Eigen::Vector3d(-1, 9, 0)},
        {o + Eigen::Vector3d(1, 0, 0), o + Eigen::Vector3d(1, 9, 0)}};
    calib::LinePairSet set;
    for (const auto& s : segs) {
      calib::LinePair p;
      p.model = s;
      p.image = {calib::project_psi(psi, 1231.7, 1018.2, s[0] + 0.1 * (s[1] - s[0])),
                 calib::project_psi(psi, 1231.7, 1018.2, s[0] + 0.9 * (s[1] - s[0]))};
      set.pairs.push_back(p);
    }
    const Eigen::Vector3d corner = o + Eigen::Vector3d(3, 9, -1);
    set.check_points.push_back({calib::project_psi(psi, 1231.7, 1018.2, corner), corner});
    return set;
  }
  std::string write_pairs(const calib::LinePairSet& set, const std::string& name = "pairs.json") const {
    const fs::path p = dir_ / name;
    std::ofstream(p) << calib::line_pairs_to_json(set).dump();
    return p.string();
  }
  std::string args(const std::string& pairs_file, const std::string& extra = "") const {
    return "calib virtual --pairs '" + pairs_file + "' --intrinsics '" + (dir_ / "k.yml").string() + "' --out '" +
           (dir_ / "out.json").string() + "' " + extra;
  }
  nlohmann::json output() const { return nlohmann::json::parse(std::ifstream(dir_ / "out.json")); }

  fs::path dir_;
};

TEST_F(CalibVirtualCli, CalibratesFromTheLinearInitialisationAndFromAGivenStart) {
  const std::string file = write_pairs(pairs());
  auto r = testing::run_loupe(args(file));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("stage gamma"));
  nlohmann::json j = output();
  ASSERT_EQ(j["cam_from_world"].size(), 4u);
  ASSERT_EQ(j["K"].size(), 3u);
  EXPECT_LT(j["residual_px"].get<double>(), 1e-4);
  EXPECT_NEAR(j["psi"]["alpha_deg"].get<double>(), 45.2, 1e-4);
  EXPECT_EQ(j["initialisation"], "linear");
  ASSERT_EQ(j["stages"].size(), 3u);
  EXPECT_EQ(j["stages"][0]["name"], "alpha");
  EXPECT_EQ(j["h_px"].size(), 8u);
  EXPECT_LT(j["check_points"]["avg_error_px"].get<double>(), 1e-3);
  EXPECT_EQ(j["covariance"]["matrix"].size(), 9u);

  // The result is a valid start; --refine-full adds the general stage.
  fs::copy_file(dir_ / "out.json", dir_ / "init.json");
  r = testing::run_loupe(args(file, "--init '" + (dir_ / "init.json").string() + "' --refine-full"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  j = output();
  EXPECT_EQ(j["initialisation"], "given");
  ASSERT_EQ(j["stages"].size(), 4u);
  EXPECT_EQ(j["stages"][3]["name"], "full");
  EXPECT_LT(j["residual_px"].get<double>(), 1e-4);
}

// An OpenCV-style intrinsics file with only the image size, K and the distortion (no
// avg_reprojection_error, as other tools write them) and a ROS camera_info file both serve.
TEST_F(CalibVirtualCli, TakesMinimalOpenCvAndRosIntrinsicsFiles) {
  const std::string file = write_pairs(pairs());
  {
    cv::FileStorage fsw((dir_ / "k.yml").string(), cv::FileStorage::WRITE);
    fsw << "image_width" << 2448 << "image_height" << 2050;
    fsw << "camera_matrix" << (cv::Mat_<double>(3, 3) << 15000, 0, 1231.7, 0, 15010, 1018.2, 0, 0, 1);
    fsw << "distortion_coefficients" << (cv::Mat_<double>(5, 1) << 0, 0, 0, 0, 0);
  }
  auto r = testing::run_loupe(args(file));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NEAR(output()["psi"]["alpha_deg"].get<double>(), 45.2, 1e-4);

  calib::write_ros_camera_info_yaml(dir_ / "camera_info.yaml", "CCD-3",
                                    calib::load_intrinsics_yaml(dir_ / "k.yml").intrinsics, cv::Size(2448, 2050));
  r = testing::run_loupe("calib virtual --pairs '" + file + "' --intrinsics '" + (dir_ / "camera_info.yaml").string() +
                         "' --out '" + (dir_ / "out.json").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NEAR(output()["psi"]["alpha_deg"].get<double>(), 45.2, 1e-4);
}

TEST_F(CalibVirtualCli, FewerThanFourPairsFail) {
  calib::LinePairSet set = pairs();
  set.pairs.resize(3);
  const auto r = testing::run_loupe(args(write_pairs(set)));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.output, HasSubstr("pairs.json"));
  EXPECT_THAT(r.output, HasSubstr("3 line pairs given, the virtual calibration needs at least 4"));
}

TEST_F(CalibVirtualCli, ADegenerateSegmentIsNamed) {
  calib::LinePairSet set = pairs();
  set.pairs[5].image[1] = set.pairs[5].image[0];
  const auto r = testing::run_loupe(args(write_pairs(set)));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.output, HasSubstr("pairs[5].image: degenerate segment"));
}

TEST_F(CalibVirtualCli, MalformedJsonAndMissingFilesAreNamed) {
  const fs::path bad = dir_ / "bad.json";
  std::ofstream(bad) << "{\"pairs\": [ {\"image\": ";
  auto r = testing::run_loupe(args(bad.string()));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.output, HasSubstr("bad.json: invalid JSON"));

  const std::string good = write_pairs(pairs());
  r = testing::run_loupe("calib virtual --pairs '" + good + "' --intrinsics '" + (dir_ / "nope.yml").string() +
                         "' --out '" + (dir_ / "out.json").string() + "'");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.output, HasSubstr("nope.yml"));

  std::ofstream(dir_ / "init.json") << "{\"psi\": {\"Ex_mm\": 1}}";
  r = testing::run_loupe(args(good, "--init '" + (dir_ / "init.json").string() + "'"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.output, HasSubstr("init.json: psi.Ey_mm"));
  EXPECT_FALSE(fs::exists(dir_ / "out.json"));
}

}  // namespace
}  // namespace loupe
