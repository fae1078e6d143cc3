// The Aravis driver against Aravis's own fake cameras: the in-process one ("Fake_1") and the
// GigE Vision one (arv-fake-gv-camera-0.8 on 127.0.0.1, run as a child process and killed
// mid-stream to check that a vanishing camera is an error within the timeout, not a hang).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>

#include "core/error.h"
#include "hw/aravis_camera.h"
#include "hw/fake_gv_camera.h"

namespace loupe::hw {
namespace {

using ::testing::HasSubstr;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

AravisCameraOptions fake_options() {
  AravisCameraOptions o;
  o.device_id = "Fake_1";
  o.timeout_s = 1.0;
  return o;
}

// A small, fast stream: the fake camera fills every pixel of every frame.
std::unique_ptr<AravisCamera> small_fake(PixelFormat format = PixelFormat::kMono8) {
  AravisCameraOptions o = fake_options();
  o.pixel_format = format;
  auto camera = std::make_unique<AravisCamera>(o);
  camera->set_roi({0, 0, 320, 240});
  camera->set_frame_rate_hz(500);
  camera->set_exposure_us(100);
  return camera;
}

TEST(AravisFakeCamera, OpensAndReportsTheSensor) {
  AravisCamera camera(fake_options());
  EXPECT_THAT(camera.name(), HasSubstr("Fake_1"));
  EXPECT_EQ(camera.sensor_size(), cv::Size(2048, 2048));
  EXPECT_EQ(camera.pixel_format(), PixelFormat::kMono8);
  EXPECT_FALSE(camera.acquiring());
}

TEST(AravisFakeCamera, GrabsMono8WithIncreasingIdsAndTimestamps) {
  auto camera = small_fake();
  Frame previous;
  for (int i = 0; i < 10; ++i) {
    Frame f = camera->grab();
    ASSERT_EQ(f.image.type(), CV_8UC1);
    ASSERT_EQ(f.image.size(), cv::Size(320, 240));
    if (i > 0) {
      EXPECT_GT(f.frame_id, previous.frame_id);
      EXPECT_GT(f.timestamp_s, previous.timestamp_s);
    }
    previous = f;
  }
  EXPECT_TRUE(camera->acquiring());
  // The fake camera draws a pattern whose brightness follows the exposure (all black at 100 us):
  // the copy is not an empty buffer. The frame being filled as the exposure changed may have been
  // exposed before it (one frame in flight, as on a real camera); the one after cannot.
  camera->set_exposure_us(5000);
  camera->grab();
  previous = camera->grab();
  double lo = 0, hi = 0;
  cv::minMaxLoc(previous.image, &lo, &hi);
  EXPECT_LT(lo, hi);
}

// A procedure grabs after a stage has settled: a frame the stream filled before that, while the
// stage moved, must not come back. (Before, grab() returned the oldest of the buffers filled
// meanwhile, up to n_buffers frames old.)
TEST(AravisFakeCamera, AGrabReturnsAFrameTakenAfterTheCallNotAnOlderBufferedOne) {
  auto camera = small_fake();
  const Frame before = camera->grab();
  // At 500 frames a second the stream fills its 8 buffers many times over while nobody grabs.
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  const auto asked = Clock::now();
  const Frame after = camera->grab();
  EXPECT_LT(seconds_since(asked), 0.5);
  EXPECT_GT(after.frame_id, before.frame_id + 8) << "a buffered frame from before the call came back";
  EXPECT_GE(camera->dropped_frames(), 7u);
  // A consumer that keeps up drops nothing: consecutive grabs get consecutive frames.
  const Frame next = camera->grab();
  EXPECT_GT(next.frame_id, after.frame_id);
}

TEST(AravisFakeCamera, GrabsMono16) {
  auto camera = small_fake(PixelFormat::kMono16);
  EXPECT_EQ(camera->pixel_format(), PixelFormat::kMono16);
  const Frame f = camera->grab();
  EXPECT_EQ(f.image.type(), CV_16UC1);
  EXPECT_EQ(f.image.size(), cv::Size(320, 240));
  // Switching back stops and restarts the stream with the new payload.
  camera->set_pixel_format(PixelFormat::kMono8);
  EXPECT_FALSE(camera->acquiring());
  EXPECT_EQ(camera->grab().image.type(), CV_8UC1);
  EXPECT_THROW(camera->set_pixel_format(PixelFormat::kBgr8), Error);
}

TEST(AravisFakeCamera, RoiShapesTheFramesAndIsChecked) {
  auto camera = small_fake();
  camera->set_roi({64, 32, 256, 128});
  EXPECT_EQ(camera->roi(), cv::Rect(64, 32, 256, 128));
  EXPECT_EQ(camera->grab().image.size(), cv::Size(256, 128));
  try {
    camera->set_roi({2000, 0, 100, 100});
    FAIL() << "an ROI outside the sensor was accepted";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("outside the 2048x2048 sensor"));
    EXPECT_THAT(e.what(), HasSubstr("Fake_1"));
  }
  camera->set_roi({});
  EXPECT_EQ(camera->roi(), cv::Rect(0, 0, 2048, 2048));
}

TEST(AravisFakeCamera, ExposureGainAndFrameRateRoundTrip) {
  AravisCamera camera(fake_options());
  camera.set_exposure_us(1234);  // the fake camera keeps whole microseconds and whole gain steps
  EXPECT_DOUBLE_EQ(camera.exposure_us(), 1234);
  camera.set_gain_db(4);
  EXPECT_DOUBLE_EQ(camera.gain_db(), 4);
  camera.set_frame_rate_hz(123);
  EXPECT_NEAR(camera.frame_rate_hz(), 123, 0.01);
  try {
    camera.set_exposure_us(1e9);
    FAIL() << "an exposure beyond the range was accepted";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("outside the camera's range"));
  }
  EXPECT_THROW(camera.set_gain_db(-5), Error);
  EXPECT_THROW(camera.set_frame_rate_hz(1e6), Error);
}

TEST(AravisFakeCamera, FrameIdsKeepIncreasingAcrossThe16BitWrap) {
  // The fake camera's ids start near 65400 and wrap from 65535 to 1, as GigE Vision 1.x does.
  auto camera = small_fake();
  camera->set_roi({0, 0, 64, 64});
  camera->set_frame_rate_hz(1000);
  camera->set_exposure_us(10);
  std::uint64_t previous = camera->grab().frame_id;
  bool crossed = false;
  for (int i = 0; i < 300; ++i) {
    const std::uint64_t id = camera->grab().frame_id;
    EXPECT_GT(id, previous);
    crossed = crossed || id > 65535;
    previous = id;
  }
  EXPECT_TRUE(crossed) << "the run never reached the wrap (last id " << previous << ")";
}

TEST(AravisFakeCamera, NoFrameWithinTheTimeoutIsAnError) {
  AravisCameraOptions o = fake_options();
  o.timeout_s = 0.3;
  AravisCamera camera(o);
  camera.set_roi({0, 0, 64, 64});
  camera.set_frame_rate_hz(0.1);  // one frame every 10 s: the first arrives only after the timeout
  // Under load, Aravis's fake stream can hold the start of acquisition until its first frame
  // (the grab returned it after 10.3 s, in a clean-clone run beside other tests, 2026-12-20); the
  // next one is 10 s away then, and that grab must time out.
  auto t0 = Clock::now();
  bool timed_out = false;
  for (int attempt = 0; attempt < 2 && !timed_out; ++attempt) {
    t0 = Clock::now();
    try {
      camera.grab();
    } catch (const Error& e) {
      timed_out = true;
      EXPECT_THAT(e.what(), HasSubstr("no complete frame within 0.3 s"));
    }
  }
  EXPECT_TRUE(timed_out) << "every grab returned a frame";
  EXPECT_LT(seconds_since(t0), 1.5);
}

TEST(AravisCameraErrors, UnknownDeviceAndBadOptionsNameTheProblem) {
  AravisCameraOptions o;
  o.device_id = "NoSuchCamera-42";
  try {
    AravisCamera camera(o);
    FAIL() << "opened a camera that does not exist";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("NoSuchCamera-42"));
  }
  o = fake_options();
  o.n_buffers = 1;
  EXPECT_THROW(o.check(), Error);
  o = fake_options();
  o.timeout_s = 0;
  EXPECT_THROW(AravisCamera{o}, Error);
}

TEST(AravisCameraList, FindsTheFakeCamera) {
  EXPECT_THAT(AravisCamera::list_devices(true), ::testing::Contains("Fake_1"));
}

TEST(AravisGigEFakeCamera, StreamsByItsIdAndItsAddressThenVanishesWithAnErrorNotAHang) {
  const std::string binary = testing::FakeGvCamera::find_binary();
  if (binary.empty()) GTEST_SKIP() << testing::FakeGvCamera::kBinary << " is not installed (Debian package aravis-tools)";
  testing::FakeGvCamera server(binary, "BARS01");
  ASSERT_TRUE(server.started());
  // Issue 16's defect first: opened by the id arv-tool lists, it streams as by its address (it
  // opened, then gave no frame within 2 s). One fake at a time on 127.0.0.1, so both in one test.
  {
    AravisCameraOptions by_id;
    by_id.device_id = "Aravis-Fake-BARS01";
    by_id.timeout_s = 2.0;
    std::unique_ptr<AravisCamera> camera;
    const auto open_start = Clock::now();
    while (!camera) {
      try {
        camera = std::make_unique<AravisCamera>(by_id);
      } catch (const Error& e) {
        if (seconds_since(open_start) > 8) FAIL() << "the fake GigE camera was never found by its id: " << e.what();
        ::usleep(100'000);
      }
    }
    EXPECT_THAT(camera->name(), HasSubstr("Aravis-Fake-BARS01"));
    camera->set_roi({0, 0, 128, 128});
    for (int i = 0; i < 2; ++i) EXPECT_EQ(camera->grab().image.size(), cv::Size(128, 128));
  }
  AravisCameraOptions o;
  o.device_id = "127.0.0.1";
  o.timeout_s = 0.5;
  // The child needs a moment to listen: retry opening for a few seconds.
  std::unique_ptr<AravisCamera> camera;
  const auto open_start = Clock::now();
  while (!camera) {
    try {
      camera = std::make_unique<AravisCamera>(o);
    } catch (const Error& e) {
      if (seconds_since(open_start) > 8) FAIL() << "the fake GigE camera never answered: " << e.what();
      ::usleep(100'000);
    }
  }
  EXPECT_THAT(camera->name(), HasSubstr("127.0.0.1"));
  camera->set_roi({0, 0, 256, 256});
  camera->set_frame_rate_hz(100);
  camera->set_exposure_us(100);
  Frame previous = camera->grab();
  for (int i = 0; i < 5; ++i) {
    const Frame f = camera->grab();
    EXPECT_EQ(f.image.size(), cv::Size(256, 256));
    EXPECT_GT(f.frame_id, previous.frame_id);
    EXPECT_GT(f.timestamp_s, previous.timestamp_s);
    previous = f;
  }

  server.kill();
  const auto t0 = Clock::now();
  int frames_after_kill = 0;
  try {
    // Frames already received may still come out of the pool; then the error.
    for (; frames_after_kill < 100; ++frames_after_kill) camera->grab();
    FAIL() << "still grabbing after the camera was killed";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("127.0.0.1"));
  }
  EXPECT_LT(seconds_since(t0), o.timeout_s + 1.5);
  EXPECT_LT(frames_after_kill, 10);
  const auto t1 = Clock::now();
  camera.reset();  // closing a vanished camera must not wait out Aravis's command retries either
  EXPECT_LT(seconds_since(t1), 2.0);
}

}  // namespace
}  // namespace loupe::hw
