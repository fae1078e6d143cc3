// The calibration set file (issue 4, §4): a full round trip through OpenCV FileStorage YAML, the
// atomic write, and the validation errors naming the file and the key.
#include "calib/calibration_set.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include "core/error.h"
#include "core/pose.h"

namespace loupe::calib {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

CalibrationSet sample_set() {
  CalibrationSet set;
  set.bench_name = "paper 002 bench";
  set.created_utc = "2026-12-14T04:40:00Z";
  CameraCalibration& c3 = set.camera_or_add("CCD-3");
  CameraIntrinsicsEntry in;
  in.intrinsics.fx = 15000.25;
  in.intrinsics.fy = 15010.5;
  in.intrinsics.s = 0.125;
  in.intrinsics.cx = 1231.7;
  in.intrinsics.cy = 1018.2;
  in.intrinsics.distortion = {-0.08, 0.6, 0.0002, -0.0001, 0.0};
  in.image_width = 2448;
  in.image_height = 2050;
  in.avg_reprojection_error_px = 0.21;
  c3.intrinsics = in;
  VirtualCameraEntry v;
  v.cam_from_world = make_isometry(rotation_from_euler_zyx(0.01, -0.02, 0.785398), Eigen::Vector3d(-0.45, -14.86, 74.8));
  v.K = in.intrinsics.K();
  v.psi.eye = {0.4518, -63.395, 42.381};
  v.psi.alpha = 0.7853981633974483;
  v.psi.beta = 1.0 / 3.0;
  v.psi.gamma = -1e-3;
  v.psi.alpha_x = 15000.25;
  v.psi.alpha_y = 15010.5;
  v.psi.s = 0.125;
  v.u0_px = 1231.7;
  v.v0_px = 1018.2;
  v.residual_px = 0.14;
  v.check_point_error_px = 0.09;
  c3.virtual_camera = v;
  set.camera_or_add("CCD-1");  // a camera with nothing calibrated yet
  ImageJacobiansEntry j;
  j.J1 << 1.0, 0.01, -0.02, 0.003, 0.99, 0.0, 0.1, 0.2, 1.01;
  j.J1_rms_residual_rad = 1e-5;
  j.J1_samples = 12;
  j.J2 << 76.9, 0.2, -0.1, 0.3, -76.8, 0.4;
  j.J2_rms_residual_px = 0.05;
  j.J2_samples = 12;
  j.J3 << 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12;
  j.J3_rms_residual_px = 0.07;
  j.J3_samples = 12;
  j.V2 = {23.29, 30.90, 1.0};
  j.V3 = {-33.21, 25.34, 1.0};
  j.V2_prime = {0.99998, -0.00646};
  j.V3_prime = {-0.6, 0.8};
  set.jacobians = j;
  return set;
}

class CalibrationSetFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("loupe_calset_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  // The sample written as YAML, with `from` replaced by `to` (exactly once).
  std::string edited(const std::string& from, const std::string& to) {
    std::string yaml = calibration_set_to_yaml(sample_set());
    const auto at = yaml.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) yaml.replace(at, from.size(), to);
    return yaml;
  }
  std::string load_error(const std::string& yaml) {
    try {
      calibration_set_from_yaml(yaml, "set.yml");
    } catch (const Error& e) {
      return e.what();
    }
    return "(no error)";
  }
  fs::path dir_;
};

TEST_F(CalibrationSetFile, RoundTripsEveryField) {
  const CalibrationSet a = sample_set();
  const fs::path file = dir_ / "bench.yml";
  save_calibration_set(a, file);
  const CalibrationSet b = load_calibration_set(file);
  EXPECT_EQ(b.format_version, kCalibrationSetFormatVersion);
  EXPECT_EQ(b.bench_name, a.bench_name);
  EXPECT_EQ(b.created_utc, a.created_utc);
  ASSERT_EQ(b.cameras.size(), 2u);
  const CameraCalibration& c = b.camera("CCD-3");
  ASSERT_TRUE(c.intrinsics && c.virtual_camera);
  EXPECT_EQ(c.intrinsics->intrinsics.K(), a.cameras[0].intrinsics->intrinsics.K());
  EXPECT_EQ(c.intrinsics->intrinsics.distortion, a.cameras[0].intrinsics->intrinsics.distortion);
  EXPECT_EQ(c.intrinsics->image_width, 2448);
  EXPECT_EQ(c.intrinsics->avg_reprojection_error_px, 0.21);
  const VirtualCameraEntry& v = *c.virtual_camera;
  EXPECT_EQ(v.cam_from_world.matrix(), a.cameras[0].virtual_camera->cam_from_world.matrix());
  EXPECT_EQ(v.K, a.cameras[0].virtual_camera->K);
  EXPECT_EQ(v.psi.vector(), a.cameras[0].virtual_camera->psi.vector());
  EXPECT_EQ(v.u0_px, 1231.7);
  EXPECT_EQ(v.residual_px, 0.14);
  ASSERT_TRUE(v.check_point_error_px);
  EXPECT_EQ(*v.check_point_error_px, 0.09);
  EXPECT_FALSE(b.camera("CCD-1").intrinsics);
  EXPECT_FALSE(b.camera("CCD-1").virtual_camera);
  ASSERT_TRUE(b.jacobians);
  EXPECT_EQ(b.jacobians->J1, a.jacobians->J1);
  EXPECT_EQ(b.jacobians->J2, a.jacobians->J2);
  EXPECT_EQ(b.jacobians->J3, a.jacobians->J3);
  EXPECT_EQ(b.jacobians->V2, a.jacobians->V2);
  EXPECT_EQ(b.jacobians->V3_prime, a.jacobians->V3_prime);
  EXPECT_EQ(b.jacobians->J3_samples, 12);
  EXPECT_EQ(b.jacobians->J2_rms_residual_px, 0.05);
  // No temporary file is left beside it.
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir_)) files += e.is_regular_file() ? 1 : 0;
  EXPECT_EQ(files, 1);
  EXPECT_THROW(b.camera("CCD-9"), Error);
}

TEST_F(CalibrationSetFile, UsesOpenCvSampleKeysAndUnitsInKeyNames) {
  const std::string yaml = calibration_set_to_yaml(sample_set());
  for (const char* key : {"camera_matrix:", "distortion_coefficients:", "avg_reprojection_error:", "image_width:",
                          "cam_from_world_mm:", "J1_rad_per_rad:", "J2_px_per_mm:", "J3_px_per_mm:",
                          "J2_rms_residual_px:", "residual_px:", "psi_alpha_rad:", "created_utc:"}) {
    EXPECT_THAT(yaml, HasSubstr(key));
  }
  EXPECT_THAT(yaml, HasSubstr("!!opencv-matrix"));
}

TEST_F(CalibrationSetFile, StampsTheCreationTimeWhenEmpty) {
  CalibrationSet s = sample_set();
  s.created_utc.clear();
  const fs::path file = dir_ / "stamped.yml";
  save_calibration_set(s, file);
  const std::string t = load_calibration_set(file).created_utc;
  EXPECT_TRUE(std::regex_match(t, std::regex(R"(\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ)"))) << t;
}

TEST_F(CalibrationSetFile, ValidationNamesTheFileAndTheKey) {
  // A 3x3 J2 instead of 2x3.
  EXPECT_THAT(load_error(edited("J2_px_per_mm: !!opencv-matrix\n      rows: 2", "J2_px_per_mm: !!opencv-matrix\n      rows: 3")),
              HasSubstr("set.yml: jacobians.J2_px_per_mm"));
  // A wrong unit in a key name.
  EXPECT_THAT(load_error(edited("J3_px_per_mm:", "J3_px_per_um:")),
              HasSubstr("jacobians.J3_px_per_mm: missing (found J3_px_per_um"));
  // A missing key.
  EXPECT_THAT(load_error(edited("residual_px:", "residual:")), HasSubstr("cameras[0].virtual.residual_px: missing"));
  // A non-number.
  EXPECT_THAT(load_error(edited("psi_alpha_rad: ", "psi_alpha_rad: abc #")), HasSubstr("cameras[0].virtual.psi_alpha_rad: expected a number"));
  // An unsupported version and a bad timestamp.
  EXPECT_THAT(load_error(edited("format_version: 1", "format_version: 7")), HasSubstr("format_version: 7 is not supported"));
  EXPECT_THAT(load_error(edited("2026-12-14T04:40:00Z", "yesterday")), HasSubstr("created_utc: expected"));
  // Not YAML at all.
  EXPECT_THAT(load_error("{{{ not yaml"), HasSubstr("set.yml"));
  EXPECT_THAT(load_error(edited("CCD-1", "CCD-3")), HasSubstr("appears twice"));
  try {
    load_calibration_set(dir_ / "missing.yml");
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("missing.yml: cannot open"));
  }
}

// OpenCV 4.6's YAML parser spun for ever on this 22-byte file (libFuzzer, tests/fuzz/): after
// the first document it looks for another, and a '-' that does not begin "---" is never consumed.
// The file is refused before the parser sees it, and so is every other way to a second document.
TEST_F(CalibrationSetFile, ASecondYamlDocumentIsRefusedBeforeOpenCvsParserSpinsOnIt) {
  EXPECT_THAT(load_error("%YAML:1.\n---L:2\n:en-\n:"), HasSubstr("line 2: content on the document marker's line"));
  const std::string good = calibration_set_to_yaml(sample_set());
  ASSERT_EQ(good.compare(0, 14, "%YAML:1.0\n---\n"), 0) << good.substr(0, 40);
  EXPECT_THAT(load_error(good + "---\nmore: 1\n"), HasSubstr("a second document"));
  EXPECT_THAT(load_error(good + "...\n-\n"), HasSubstr("a document end marker"));
  EXPECT_THAT(load_error("%YAML:1.0\n---\n  format_version: 1\n-\n"),
              HasSubstr("line 3: expected keys (key: value) at the top level"));
  EXPECT_THAT(load_error("%YAML:1.0\n---\n{format_version: 1}\n-\n"), HasSubstr("line 3: expected keys"));
  EXPECT_THAT(load_error(edited("bench_name: ", std::string("bench_name: a\0b ", 15))), HasSubstr("a control character"));
  // What FileStorage writes, comments and blank lines are read as before.
  EXPECT_NO_THROW(calibration_set_from_yaml("%YAML:1.0\n# made by hand\n" + good.substr(10) + "\n# the end\n",
                                            "commented.yml"));
}

TEST_F(CalibrationSetFile, RefusesANonRigidPoseAndABadCameraMatrix) {
  CalibrationSet s = sample_set();
  s.cameras[0].virtual_camera->cam_from_world.matrix()(0, 0) = 2.0;
  EXPECT_THROW(save_calibration_set(s, dir_ / "bad.yml"), Error);
  EXPECT_FALSE(fs::exists(dir_ / "bad.yml"));
  s = sample_set();
  s.cameras[0].virtual_camera->K(2, 2) = 0.0;
  try {
    calibration_set_to_yaml(s);
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("cameras[0].virtual.camera_matrix"));
  }
}

// A full disk while a calibration is saved over a good one (a file-size limit in a child, SIGXFSZ
// ignored as loupe's main() does): the save fails saying so, and the file is the old one, whole,
// with no partial copy beside it.
TEST(CalibrationSet, AFullDiskLeavesTheOldFileWhole) {
  const fs::path dir = fs::temp_directory_path() / ("loupe_calib_full_disk_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path file = dir / "calibration.yml";
  CalibrationSet old_set = sample_set();
  old_set.bench_name = "old";
  save_calibration_set(old_set, file);
  const std::string old_text = calibration_set_to_yaml(load_calibration_set(file));
  CalibrationSet new_set = sample_set();
  const auto intrinsics = new_set.cameras[0].intrinsics;  // a copy: camera_or_add may move the cameras
  for (int i = 0; i < 40; ++i) new_set.camera_or_add("camera " + std::to_string(i)).intrinsics = intrinsics;
  ASSERT_GT(calibration_set_to_yaml(new_set).size(), 2 * fs::file_size(file));

  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::signal(SIGXFSZ, SIG_IGN);
    const auto size = static_cast<rlim_t>(fs::file_size(file) + 100);
    const rlimit limit{size, size};
    ::setrlimit(RLIMIT_FSIZE, &limit);
    try {
      save_calibration_set(new_set, file);
    } catch (const Error& e) {
      ::_exit(std::string(e.what()).find("the file is unchanged") != std::string::npos ? 0 : 2);
    }
    ::_exit(1);  // saved: the limit did not bite
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFEXITED(status)) << "status " << status;
  EXPECT_EQ(WEXITSTATUS(status), 0);
  EXPECT_EQ(calibration_set_to_yaml(load_calibration_set(file)), old_text);
  for (const auto& entry : fs::directory_iterator(dir)) EXPECT_EQ(entry.path(), file);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace loupe::calib
