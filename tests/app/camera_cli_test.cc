// `loupe camera` as a user runs it: grabbing from Aravis's in-process fake camera and from a
// recorded sequence into image-sequence folders, and the errors for bad input.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "app/run_loupe.h"

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>

#include "hw/image_sequence_camera.h"

namespace loupe {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

using testing::CommandResult;
using testing::run_loupe;

class CameraCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("loupe_camcli_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

TEST_F(CameraCli, GrabsFromTheFakeAravisCameraIntoASequence) {
  const CommandResult r = run_loupe("camera grab --backend aravis --device Fake_1 --frames 4 --roi 16,8,160,120 "
                                    "--exposure-us 3000 --gain-db 2 --frame-rate-hz 200 --out " + path("fake"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("ROI 16,8,160,120"));
  EXPECT_THAT(r.output, HasSubstr("frame 4/4"));
  EXPECT_THAT(r.output, HasSubstr(path("fake/frame_000003.png")));
  EXPECT_THAT(r.output, HasSubstr(path("fake/frames.csv")));
  hw::ImageSequenceCamera playback(path("fake"));
  ASSERT_EQ(playback.size(), 4u);
  EXPECT_EQ(playback.pixel_format(), hw::PixelFormat::kMono8);
  EXPECT_EQ(playback.sensor_size(), cv::Size(160, 120));
  hw::Frame previous = playback.grab();
  for (int i = 1; i < 4; ++i) {
    const hw::Frame f = playback.grab();
    EXPECT_GT(f.frame_id, previous.frame_id);
    EXPECT_GT(f.timestamp_s, previous.timestamp_s);
    previous = f;
  }
}

TEST_F(CameraCli, ReplaysASequenceIdentically) {
  ASSERT_EQ(run_loupe("camera grab --backend aravis --device Fake_1 --pixel-format Mono16 --frames 3 "
                      "--roi 0,0,64,48 --out " + path("a")).exit_code, 0);
  const CommandResult r = run_loupe("camera grab --backend sequence --device " + path("a") + " --frames 3 --out " +
                                    path("b"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  hw::ImageSequenceCamera a(path("a")), b(path("b"));
  EXPECT_EQ(b.pixel_format(), hw::PixelFormat::kMono16);
  for (int i = 0; i < 3; ++i) {
    const hw::Frame fa = a.grab(), fb = b.grab();
    EXPECT_EQ(fa.frame_id, fb.frame_id);
    EXPECT_EQ(fa.timestamp_s, fb.timestamp_s);
    EXPECT_EQ(cv::norm(fa.image, fb.image, cv::NORM_INF), 0.0);
  }
}

TEST_F(CameraCli, BadInputIsAnErrorThatNamesIt) {
  CommandResult r = run_loupe("camera grab --backend sequence --device " + path("nowhere") + " --out " + path("o"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("nowhere: no such image-sequence folder"));

  r = run_loupe("camera grab --backend aravis --device Fake_1 --roi 1,2,3 --out " + path("o2"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("--roi \"1,2,3\""));

  r = run_loupe("camera grab --backend aravis --device Fake_1 --exposure-us 1e12 --out " + path("o3"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("outside the camera's range"));

  r = run_loupe("camera grab --backend webcam --device 0 --out " + path("o4"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.output, HasSubstr("--backend"));

  // The sequence recorded into an existing recording is refused, not mixed in.
  ASSERT_EQ(run_loupe("camera grab --backend aravis --device Fake_1 --frames 1 --roi 0,0,8,8 --out " + path("r"))
                .exit_code, 0);
  r = run_loupe("camera grab --backend aravis --device Fake_1 --frames 1 --roi 0,0,8,8 --out " + path("r"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("a recording is already there"));
}

TEST_F(CameraCli, ListsTheFakeCamera) {
  const CommandResult r = run_loupe("camera list --fake");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("Fake_1"));
}

}  // namespace
}  // namespace loupe
