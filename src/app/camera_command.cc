// `loupe camera`: grab frames from a real camera (Aravis/GenICam, OpenCV VideoCapture) or a
// recorded image sequence into an image-sequence folder; list the GenICam cameras.
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>

#include "app/commands.h"
#include "core/error.h"
#include "hw/aravis_camera.h"
#include "hw/frame_recorder.h"
#include "hw/image_sequence_camera.h"
#include "hw/opencv_camera.h"

namespace loupe::app {
namespace {

struct GrabArgs {
  std::string backend, device, out, roi, pixel_format = "Mono8";
  int frames = 10;
  double exposure_us = 0, gain_db = 0, frame_rate_hz = 0, timeout_s = 2.0;
  CLI::Option *exposure = nullptr, *gain = nullptr, *rate = nullptr, *format = nullptr;
};

cv::Rect parse_roi(const std::string& text) {
  cv::Rect r;
  char tail = 0;
  if (std::sscanf(text.c_str(), "%d,%d,%d,%d%c", &r.x, &r.y, &r.width, &r.height, &tail) != 4 || r.width <= 0 ||
      r.height <= 0) {
    throw Error("--roi \"" + text + "\": expected x,y,width,height in pixels (width, height > 0)");
  }
  return r;
}

std::unique_ptr<hw::CameraDevice> open_camera(const GrabArgs& a) {
  if (a.backend == "aravis") {
    if (a.pixel_format == "BGR8") throw Error("--pixel-format BGR8: the aravis backend gives Mono8 or Mono16");
    hw::AravisCameraOptions o;
    o.device_id = a.device;
    o.pixel_format = a.pixel_format == "Mono16" ? hw::PixelFormat::kMono16 : hw::PixelFormat::kMono8;
    o.timeout_s = a.timeout_s;
    return std::make_unique<hw::AravisCamera>(o);
  }
  if (a.backend == "opencv") {
    if (a.pixel_format == "Mono16") throw Error("--pixel-format Mono16: the opencv backend gives Mono8 or BGR8");
    hw::OpenCvCameraOptions o;
    o.source = a.device;
    o.to_mono = a.pixel_format == "Mono8";
    return std::make_unique<hw::OpenCvCamera>(o);
  }
  if (a.format->count() > 0) throw Error("--pixel-format: a sequence plays back the format it was recorded in");
  return std::make_unique<hw::ImageSequenceCamera>(a.device);
}

void run_grab(const GrabArgs& a) {
  if (a.frames <= 0) throw Error("--frames must be > 0, got " + std::to_string(a.frames));
  std::unique_ptr<hw::CameraDevice> camera = open_camera(a);
  // Settings in the order a camera needs them: the region first (it may bound the others).
  if (!a.roi.empty()) camera->set_roi(parse_roi(a.roi));
  if (a.rate->count() > 0) camera->set_frame_rate_hz(a.frame_rate_hz);
  if (a.exposure->count() > 0) camera->set_exposure_us(a.exposure_us);
  if (a.gain->count() > 0) camera->set_gain_db(a.gain_db);
  const cv::Rect roi = camera->roi();
  std::cout << "camera: " << camera->name() << ", " << to_string(camera->pixel_format()) << ", ROI " << roi.x << ","
            << roi.y << "," << roi.width << "," << roi.height << '\n';
  hw::FrameRecorder recorder(a.out);
  double first_t = 0;
  for (int i = 0; i < a.frames; ++i) {
    const hw::Frame frame = camera->grab();
    if (i == 0) first_t = frame.timestamp_s;
    const auto path = recorder.record(frame);
    std::ostringstream line;
    line.precision(6);
    line << std::fixed << "frame " << (i + 1) << "/" << a.frames << " id " << frame.frame_id << " t+"
         << (frame.timestamp_s - first_t) << " s " << path.string();
    std::cout << line.str() << std::endl;  // flushed: progress shows as it happens
  }
  std::cout << recorder.index_file().string() << '\n';
}

}  // namespace

void add_camera_command(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("camera", "Grab frames from a camera or list the GenICam cameras");
  cmd->require_subcommand(1);

  auto args = std::make_shared<GrabArgs>();
  CLI::App* grab = cmd->add_subcommand("grab", "Grab frames into an image-sequence folder (PNG + frames.csv)");
  grab->add_option("--backend", args->backend, "aravis (GenICam), opencv (VideoCapture) or sequence (a recording)")
      ->required()
      ->check(CLI::IsMember({"aravis", "opencv", "sequence"}));
  grab->add_option("--device", args->device,
                   "aravis: device id or IP (Fake_1 = the built-in fake camera); opencv: index, file, "
                   "pattern or GStreamer pipeline; sequence: the folder")
      ->required();
  grab->add_option("--frames", args->frames, "Number of frames to grab")->capture_default_str();
  grab->add_option("--out", args->out, "Output folder (must not hold a recording yet)")->required();
  args->exposure = grab->add_option("--exposure-us", args->exposure_us, "Exposure time in microseconds");
  args->gain = grab->add_option("--gain-db", args->gain_db, "Gain in dB");
  args->rate = grab->add_option("--frame-rate-hz", args->frame_rate_hz, "Frame rate in Hz");
  grab->add_option("--roi", args->roi, "Region of interest x,y,width,height in sensor pixels");
  args->format = grab->add_option("--pixel-format", args->pixel_format,
                   "aravis: Mono8 or Mono16; opencv: Mono8 converts colour to grey, BGR8 keeps colour")
      ->capture_default_str()
      ->check(CLI::IsMember({"Mono8", "Mono16", "BGR8"}));
  grab->add_option("--timeout-s", args->timeout_s, "aravis: give up when no frame arrives for this long")
      ->capture_default_str();
  grab->callback([args] { run_grab(*args); });

  auto fake = std::make_shared<bool>(false);
  CLI::App* list = cmd->add_subcommand("list", "List the GenICam cameras Aravis finds");
  list->add_flag("--fake", *fake, "Include Aravis's in-process fake camera");
  list->callback([fake] {
    for (const std::string& id : hw::AravisCamera::list_devices(*fake)) std::cout << id << '\n';
  });
}

}  // namespace loupe::app
