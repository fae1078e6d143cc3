// The image-sequence format: FrameRecorder writes it, ImageSequenceCamera plays it back exactly,
// and every malformed folder or index is an error that names the file (and line).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "hw/frame_recorder.h"
#include "hw/image_sequence_camera.h"

namespace loupe::hw {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

class ImageSequence : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("loupe_seq_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // A folder with the given frames.csv text and 8-bit 4x3 images named in `images`.
  fs::path folder_with(const std::string& csv, const std::vector<std::string>& images) {
    const fs::path folder = dir_ / "hand";
    fs::create_directories(folder);
    std::ofstream(folder / "frames.csv") << csv;
    for (const auto& name : images) cv::imwrite((folder / name).string(), cv::Mat(3, 4, CV_8UC1, cv::Scalar(7)));
    return folder;
  }

  // The message of the Error that `f` throws; fails the test when it throws none.
  template <typename F>
  std::string error_of(F f) {
    try {
      f();
    } catch (const Error& e) {
      return e.what();
    }
    ADD_FAILURE() << "no loupe::Error thrown";
    return {};
  }

  fs::path dir_;
};

std::vector<Frame> sample_frames(int type) {
  cv::RNG rng(42);
  // Awkward timestamps (no short decimal form) and gaps in the ids, as a real camera gives.
  const std::vector<std::uint64_t> ids = {3, 4, 7, 65536, 65537};
  const std::vector<double> times = {1797216286.3550842, 1797216286.3601081, 0.1 + 0.2 + 1797216286.37, 1797216287.0,
                                     1797216287.0};
  std::vector<Frame> frames;
  for (size_t i = 0; i < ids.size(); ++i) {
    Frame f;
    f.image.create(48, 64, type);
    rng.fill(f.image, cv::RNG::UNIFORM, 0, type == CV_16UC1 ? 65536 : 256);
    f.frame_id = ids[i];
    f.timestamp_s = times[i];
    frames.push_back(f);
  }
  return frames;
}

void expect_round_trip(const fs::path& folder, const std::vector<Frame>& frames, PixelFormat format) {
  ImageSequenceCamera camera(folder);
  EXPECT_EQ(camera.size(), frames.size());
  EXPECT_EQ(camera.pixel_format(), format);
  EXPECT_EQ(camera.sensor_size(), frames[0].image.size());
  for (const Frame& expected : frames) {
    const Frame f = camera.grab();
    EXPECT_EQ(f.frame_id, expected.frame_id);
    EXPECT_EQ(f.timestamp_s, expected.timestamp_s);  // bit-identical, not near
    ASSERT_EQ(f.image.type(), expected.image.type());
    EXPECT_EQ(cv::norm(f.image, expected.image, cv::NORM_INF), 0.0);
  }
  EXPECT_THROW(camera.grab(), Error);
}

TEST_F(ImageSequence, RecorderAndCameraRoundTripMono16Exactly) {
  const auto frames = sample_frames(CV_16UC1);
  {
    FrameRecorder recorder(dir_ / "rec");
    for (const Frame& f : frames) {
      const fs::path path = recorder.record(f);
      EXPECT_TRUE(fs::exists(path));
    }
    EXPECT_EQ(recorder.frames_recorded(), frames.size());
  }
  expect_round_trip(dir_ / "rec", frames, PixelFormat::kMono16);
  double hi = 0;
  cv::minMaxLoc(ImageSequenceCamera(dir_ / "rec").grab().image, nullptr, &hi);
  EXPECT_GT(hi, 255);  // 16 bits really kept
}

TEST_F(ImageSequence, RoundTripsMono8AndBgr8AndTiff) {
  const auto grey = sample_frames(CV_8UC1);
  {
    FrameRecorder recorder(dir_ / "grey");
    for (const Frame& f : grey) recorder.record(f);
  }
  expect_round_trip(dir_ / "grey", grey, PixelFormat::kMono8);
  const auto colour = sample_frames(CV_8UC3);
  {
    FrameRecorderOptions o;
    o.extension = ".tiff";
    FrameRecorder recorder(dir_ / "colour", o);
    EXPECT_EQ(recorder.record(colour[0]).extension(), ".tiff");
    for (size_t i = 1; i < colour.size(); ++i) recorder.record(colour[i]);
  }
  expect_round_trip(dir_ / "colour", colour, PixelFormat::kBgr8);
}

TEST_F(ImageSequence, EveryRowIsOnDiskAsSoonAsItsFrameIsRecorded) {
  const auto frames = sample_frames(CV_8UC1);
  FrameRecorder recorder(dir_ / "live");
  for (size_t i = 0; i < frames.size(); ++i) {
    recorder.record(frames[i]);
    // Read by another reader while the recorder is still open: what a crash now would leave.
    const auto entries = read_sequence_index(dir_ / "live");
    ASSERT_EQ(entries.size(), i + 1);
    EXPECT_EQ(entries.back().timestamp_s, frames[i].timestamp_s);
  }
  // Only the images and the index: no temporary files left behind.
  int files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir_ / "live")) ++files;
  EXPECT_EQ(files, static_cast<int>(frames.size()) + 1);
}

TEST_F(ImageSequence, RecorderRefusesWhatTheFormatCannotHold) {
  const auto frames = sample_frames(CV_8UC1);
  {
    FrameRecorder recorder(dir_ / "r");
    recorder.record(frames[1]);
    EXPECT_THAT(error_of([&] { recorder.record(frames[0]); }), HasSubstr("does not increase"));
    EXPECT_THAT(error_of([&] { recorder.record(Frame{}); }), HasSubstr("empty frame"));
    Frame nan = frames[4];
    nan.timestamp_s = std::nan("");
    EXPECT_THAT(error_of([&] { recorder.record(nan); }), HasSubstr("no finite timestamp"));
  }
  EXPECT_THAT(error_of([&] { FrameRecorder again(dir_ / "r"); }), HasSubstr("a recording is already there"));
  FrameRecorderOptions jpeg;
  jpeg.extension = ".jpg";
  EXPECT_THAT(error_of([&] { FrameRecorder r(dir_ / "j", jpeg); }), HasSubstr("not lossless"));
}

TEST_F(ImageSequence, PlaybackReportsRateAndCutsTheRoi) {
  const fs::path folder = folder_with("frame_id,timestamp_s,file\r\n0,10,a.png\r\n1,10.5,b.png\r\n2,11,c.png", {"a.png", "b.png", "c.png"});
  ImageSequenceCamera camera(folder);
  EXPECT_DOUBLE_EQ(camera.frame_rate_hz(), 2.0);
  camera.set_roi({1, 1, 2, 2});
  EXPECT_EQ(camera.grab().image.size(), cv::Size(2, 2));
  EXPECT_THAT(error_of([&] { camera.set_roi({3, 0, 2, 2}); }), HasSubstr("outside the 4x3 frames"));
  EXPECT_THAT(error_of([&] { camera.set_exposure_us(100); }), HasSubstr("cannot change its exposure"));
  EXPECT_THROW(camera.set_gain_db(1), Error);
  EXPECT_THROW(camera.set_frame_rate_hz(1), Error);
  EXPECT_TRUE(std::isnan(camera.exposure_us()));
  camera.grab();
  camera.grab();
  EXPECT_THAT(error_of([&] { camera.grab(); }), HasSubstr("end of the sequence after 3 frames"));
  camera.rewind();
  EXPECT_EQ(camera.grab().frame_id, 0u);
}

TEST_F(ImageSequence, MissingFolderAndIndexAreNamed) {
  EXPECT_THAT(error_of([&] { ImageSequenceCamera c(dir_ / "nope"); }), HasSubstr("nope: no such image-sequence folder"));
  EXPECT_THAT(error_of([&] { ImageSequenceCamera c(dir_); }), HasSubstr("frames.csv: cannot open"));
}

TEST_F(ImageSequence, MalformedIndexesNameTheFileAndLine) {
  const std::vector<std::string> imgs = {"a.png", "b.png"};
  const std::pair<std::string, std::string> cases[] = {
      {"", "empty file"},
      {"id,time,file\n0,1,a.png\n", "frames.csv:1: expected the header"},
      {"frame_id,timestamp_s,file\n", "no frames"},
      {"frame_id,timestamp_s,file\n0,1\n", "frames.csv:2: expected 3 fields"},
      {"frame_id,timestamp_s,file\n0,1,a.png,x\n", "frames.csv:2: expected 3 fields"},
      {"frame_id,timestamp_s,file\n-1,1,a.png\n", "frames.csv:2: frame_id \"-1\" is not an unsigned integer"},
      {"frame_id,timestamp_s,file\n0,soon,a.png\n", "frames.csv:2: timestamp_s \"soon\" is not a finite number"},
      {"frame_id,timestamp_s,file\n0,inf,a.png\n", "is not a finite number"},
      {"frame_id,timestamp_s,file\n0,1,a.png\n0,2,b.png\n", "frames.csv:3: frame_id 0 does not increase"},
      {"frame_id,timestamp_s,file\n0,2,a.png\n1,1,b.png\n", "frames.csv:3: timestamp_s 1 goes backwards"},
      {"frame_id,timestamp_s,file\n0,1,a.png\n1,2,missing.png\n", "frames.csv:3: image"},
      {"frame_id,timestamp_s,file\n0,1,a.png\n\n", "frames.csv:3: expected 3 fields"},
  };
  for (const auto& [csv, message] : cases) {
    const fs::path folder = folder_with(csv, imgs);
    EXPECT_THAT(error_of([&] { ImageSequenceCamera c(folder); }), HasSubstr(message)) << "for:\n" << csv;
    fs::remove_all(folder);
  }
}

TEST_F(ImageSequence, UnreadableOrMismatchedImagesAreNamed) {
  fs::path folder = folder_with("frame_id,timestamp_s,file\n0,1,a.png\n1,2,b.png\n", {"a.png"});
  std::ofstream(folder / "b.png") << "not a png";
  ImageSequenceCamera camera(folder);
  camera.grab();
  EXPECT_THAT(error_of([&] { camera.grab(); }), HasSubstr("b.png: cannot read image"));
  cv::imwrite((folder / "b.png").string(), cv::Mat(5, 5, CV_8UC1, cv::Scalar(1)));
  camera.rewind();
  camera.grab();
  EXPECT_THAT(error_of([&] { camera.grab(); }), HasSubstr("differs from the first frame"));
}

}  // namespace
}  // namespace loupe::hw
