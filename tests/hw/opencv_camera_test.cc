// The VideoCapture camera on sources the test writes itself: an MJPG .avi (cv::VideoWriter) and
// an image-file pattern.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "core/error.h"
#include "hw/opencv_camera.h"

namespace loupe::hw {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

constexpr int kFrames = 12;
constexpr double kFps = 10.0;

// Frame i is uniformly grey at 20 * i: MJPG keeps a flat image's level within a count or two.
cv::Mat frame_image(int i) { return cv::Mat(96, 128, CV_8UC3, cv::Scalar::all(20 * i)); }

class OpenCvCameraTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("loupe_cvcam_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write_video() const {
    const std::string path = (dir_ / "clip.avi").string();
    cv::VideoWriter writer(path, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), kFps, {128, 96}, true);
    EXPECT_TRUE(writer.isOpened());
    for (int i = 0; i < kFrames; ++i) writer.write(frame_image(i));
    return path;
  }

  std::string write_pattern(int n) const {
    for (int i = 0; i < n; ++i) {
      char name[32];
      std::snprintf(name, sizeof name, "img_%04d.png", i);
      cv::imwrite((dir_ / name).string(), cv::Mat(40, 50, CV_8UC1, cv::Scalar(30 * i + 5)));
    }
    return (dir_ / "img_%04d.png").string();
  }

  fs::path dir_;
};

TEST_F(OpenCvCameraTest, PlaysAnMjpgVideoWithItsTimestamps) {
  OpenCvCameraOptions o;
  o.source = write_video();
  OpenCvCamera camera(o);
  EXPECT_EQ(camera.pixel_format(), PixelFormat::kBgr8);
  EXPECT_EQ(camera.sensor_size(), cv::Size(128, 96));
  EXPECT_NEAR(camera.frame_rate_hz(), kFps, 1e-6);
  for (int i = 0; i < kFrames; ++i) {
    const Frame f = camera.grab();
    EXPECT_EQ(f.frame_id, static_cast<std::uint64_t>(i));
    EXPECT_NEAR(f.timestamp_s, i / kFps, 1e-9);
    ASSERT_EQ(f.image.type(), CV_8UC3);
    EXPECT_NEAR(cv::mean(f.image)[0], 20 * i, 3.0) << "frame " << i;
  }
  try {
    camera.grab();
    FAIL() << "read past the end";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("end of the recording after 12 frames"));
    EXPECT_THAT(e.what(), HasSubstr("clip.avi"));
  }
}

TEST_F(OpenCvCameraTest, ConvertsToMonoAndCutsTheRoi) {
  OpenCvCameraOptions o;
  o.source = write_video();
  o.to_mono = true;
  OpenCvCamera camera(o);
  EXPECT_EQ(camera.pixel_format(), PixelFormat::kMono8);
  camera.set_roi({10, 20, 50, 40});
  EXPECT_EQ(camera.roi(), cv::Rect(10, 20, 50, 40));
  const Frame f = camera.grab();
  EXPECT_EQ(f.image.type(), CV_8UC1);
  EXPECT_EQ(f.image.size(), cv::Size(50, 40));
  try {
    camera.set_roi({100, 0, 50, 40});
    FAIL() << "an ROI outside the frame was accepted";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("outside the 128x96 frame"));
  }
}

TEST_F(OpenCvCameraTest, PlaysAnImagePatternLosslessly) {
  OpenCvCameraOptions o;
  o.source = write_pattern(4);
  o.to_mono = true;
  o.nominal_fps = 5;
  OpenCvCamera camera(o);
  EXPECT_EQ(camera.sensor_size(), cv::Size(50, 40));
  for (int i = 0; i < 4; ++i) {
    const Frame f = camera.grab();
    EXPECT_EQ(f.frame_id, static_cast<std::uint64_t>(i));
    EXPECT_NEAR(f.timestamp_s, i / 5.0, 1e-9);
    EXPECT_EQ(cv::mean(f.image)[0], 30 * i + 5);
  }
  EXPECT_THROW(camera.grab(), Error);
}

TEST_F(OpenCvCameraTest, RecordingsRefuseLiveSettings) {
  OpenCvCameraOptions o;
  o.source = write_video();
  OpenCvCamera camera(o);
  EXPECT_THROW(camera.set_exposure_us(1000), Error);
  EXPECT_THROW(camera.set_frame_rate_hz(30), Error);
  try {
    camera.set_gain_db(3);
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("no gain in dB"));
  }
  EXPECT_TRUE(std::isnan(camera.exposure_us()));
  EXPECT_TRUE(std::isnan(camera.gain_db()));
}

TEST_F(OpenCvCameraTest, BadSourcesNameTheSource) {
  const std::pair<std::string, std::string> cases[] = {
      {(dir_ / "missing.avi").string(), "missing.avi': no such file"},
      {(dir_ / "none_%04d.png").string(), "none_%04d.png'"},
      {"97", "'97': cannot open"},
  };
  for (const auto& [source, message] : cases) {
    OpenCvCameraOptions o;
    o.source = source;
    try {
      OpenCvCamera camera(o);
      ADD_FAILURE() << "opened " << source;
    } catch (const Error& e) {
      EXPECT_THAT(e.what(), HasSubstr(message));
    }
  }
  OpenCvCameraOptions empty;
  EXPECT_THROW(OpenCvCamera{empty}, Error);
}

}  // namespace
}  // namespace loupe::hw
