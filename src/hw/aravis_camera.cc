#include "hw/aravis_camera.h"

#include <arv.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <sstream>
#include <thread>
#include <utility>

#include "core/error.h"
#include "core/log.h"

namespace loupe::hw {
namespace {

using Clock = std::chrono::steady_clock;

// Grabs wait in slices this long so that a control-lost signal ends the wait early.
constexpr guint64 kPopSliceUs = 50'000;

ArvPixelFormat to_arv(PixelFormat format) {
  switch (format) {
    case PixelFormat::kMono8: return ARV_PIXEL_FORMAT_MONO_8;
    case PixelFormat::kMono16: return ARV_PIXEL_FORMAT_MONO_16;
    case PixelFormat::kBgr8: break;
  }
  throw Error(std::string("aravis camera: pixel format ") + to_string(format) +
              " is not supported (Mono8 or Mono16)");
}

std::string fmt(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

}  // namespace

void AravisCameraOptions::check() const {
  if (n_buffers < 2) throw Error("aravis camera options: n_buffers must be >= 2, got " + std::to_string(n_buffers));
  if (!(timeout_s > 0.0) || !std::isfinite(timeout_s)) {
    throw Error("aravis camera options: timeout_s must be > 0, got " + fmt(timeout_s));
  }
  (void)to_arv(pixel_format);
}

struct AravisCamera::Impl {
  AravisCameraOptions options;
  std::string label;  // how errors name the camera
  std::string name;
  ArvCamera* camera = nullptr;
  ArvDevice* device = nullptr;  // owned by camera
  ArvStream* stream = nullptr;
  gulong control_lost_handler = 0;
  std::atomic<bool> control_lost{false};
  bool acquiring = false;
  bool timed_out = false;  // the last grab got nothing: the device may be gone
  PixelFormat format = PixelFormat::kMono8;
  std::uint64_t incomplete = 0;
  std::uint64_t dropped = 0;  // filled before a grab() asked, and handed back unread
  bool have_last_id = false;
  std::uint64_t last_raw_id = 0, last_id = 0;

  // Throws when err is set, with what was being done and the camera's name; frees err.
  void check(GError* err, const std::string& what) const {
    if (err == nullptr) return;
    const std::string message = err->message;
    g_error_free(err);
    throw Error(label + ": " + what + ": " + message);
  }

  static void on_control_lost(ArvDevice*, gpointer self) {
    // Runs on Aravis's heartbeat thread: only flag it, grab() reports it.
    static_cast<Impl*>(self)->control_lost.store(true);
  }

  void stop() {
    if (!acquiring) return;
    acquiring = false;
    // A device that is gone would make every command wait out its retries.
    if (!control_lost.load() && !timed_out) {
      GError* err = nullptr;
      arv_camera_stop_acquisition(camera, &err);
      if (err != nullptr) {
        LOUPE_LOG(kWarn, label << ": stopping acquisition: " << err->message);
        g_error_free(err);
      }
    }
    g_clear_object(&stream);  // joins the stream thread and frees its buffers
  }

  void start() {
    if (acquiring) return;
    if (control_lost.load()) throw Error(label + ": control of the camera was lost");
    GError* err = nullptr;
    stream = arv_camera_create_stream(camera, nullptr, nullptr, &err);
    check(err, "cannot create a stream");
    if (stream == nullptr) throw Error(label + ": cannot create a stream");
    if (ARV_IS_GV_STREAM(stream)) {
      // Without root, Aravis falls back to a plain socket whose default receive buffer is far
      // smaller than a frame: packets get lost. Auto sizes it to the payload.
      g_object_set(stream, "socket-buffer", ARV_GV_STREAM_SOCKET_BUFFER_AUTO, nullptr);
    }
    const guint payload = arv_camera_get_payload(camera, &err);
    check(err, "cannot read the payload size");
    for (int i = 0; i < options.n_buffers; ++i) arv_stream_push_buffer(stream, arv_buffer_new_allocate(payload));
    arv_camera_start_acquisition(camera, &err);
    if (err != nullptr) g_clear_object(&stream);
    check(err, "cannot start acquisition");
    acquiring = true;
    timed_out = false;
  }

  // The buffers filled before this grab() hold frames exposed before it (before a stage settled or
  // a setting changed, say): they go back to the stream, so that grab() returns the next frame,
  // as CameraDevice promises. Their ids still count, so the unwrapped ids stay the device's. At
  // most the pool's worth: a buffer handed back may be filled again while this runs.
  void drop_filled_buffers() {
    for (int k = 0; k < options.n_buffers; ++k) {
      ArvBuffer* buffer = arv_stream_try_pop_buffer(stream);
      if (buffer == nullptr) break;
      if (arv_buffer_get_status(buffer) == ARV_BUFFER_STATUS_SUCCESS) unwrap(arv_buffer_get_frame_id(buffer));
      ++dropped;
      arv_stream_push_buffer(stream, buffer);
    }
  }

  std::uint64_t unwrap(std::uint64_t raw) {
    std::uint64_t id = raw;
    if (have_last_id) {
      if (raw > last_raw_id) {
        id = last_id + (raw - last_raw_id);
      } else if (last_raw_id <= 0xffff) {
        // GigE Vision 1.x block ids are 16 bits and wrap from 65535 to 1 (0 is never used).
        id = last_id + (raw + 0xffff - last_raw_id);
        if (id == last_id) ++id;
      } else {
        id = last_id + 1;  // the device restarted its count
      }
    }
    have_last_id = true;
    last_raw_id = raw;
    last_id = id;
    return id;
  }

  Frame copy(ArvBuffer* buffer) {
    const ArvPixelFormat pf = arv_buffer_get_image_pixel_format(buffer);
    int type = 0;
    int bytes_per_pixel = 0;
    if (pf == ARV_PIXEL_FORMAT_MONO_8) {
      type = CV_8UC1;
      bytes_per_pixel = 1;
    } else if (pf == ARV_PIXEL_FORMAT_MONO_16) {
      type = CV_16UC1;
      bytes_per_pixel = 2;
    } else {
      std::ostringstream s;
      s << label << ": the camera sent pixel format 0x" << std::hex << pf << " (Mono8 or Mono16 expected)";
      throw Error(s.str());
    }
    const int width = arv_buffer_get_image_width(buffer);
    const int height = arv_buffer_get_image_height(buffer);
    gint pad_x = 0, pad_y = 0;
    arv_buffer_get_image_padding(buffer, &pad_x, &pad_y);
    size_t size = 0;
    const void* data = arv_buffer_get_image_data(buffer, &size);
    const size_t step = static_cast<size_t>(width) * bytes_per_pixel + static_cast<size_t>(pad_x);
    if (data == nullptr || width <= 0 || height <= 0 ||
        size < step * static_cast<size_t>(height - 1) + static_cast<size_t>(width) * bytes_per_pixel) {
      throw Error(label + ": the camera sent a buffer of " + std::to_string(size) + " bytes for a " +
                  std::to_string(width) + "x" + std::to_string(height) + " image");
    }
    Frame frame;
    frame.image = cv::Mat(height, width, type, const_cast<void*>(data), step).clone();
    guint64 ts = arv_buffer_get_timestamp(buffer);
    if (ts == 0) ts = arv_buffer_get_system_timestamp(buffer);
    frame.timestamp_s = static_cast<double>(ts) * 1e-9;
    frame.frame_id = unwrap(arv_buffer_get_frame_id(buffer));
    return frame;
  }

  // The limits of a float feature, for error messages that say what is allowed.
  void check_bounds(double value, double lo, double hi, const std::string& what) const {
    if (!(value >= lo && value <= hi)) {
      throw Error(label + ": " + what + " " + fmt(value) + " is outside the camera's range [" + fmt(lo) +
                  ", " + fmt(hi) + "]");
    }
  }
};

namespace {

// The address of a GigE Vision device, "" for others.
std::string gige_address(ArvDevice* device) {
  if (device == nullptr || !ARV_IS_GV_DEVICE(device)) return "";
  GSocketAddress* a = arv_gv_device_get_device_address(ARV_GV_DEVICE(device));  // the device's
  if (a == nullptr || !G_IS_INET_SOCKET_ADDRESS(a)) return "";
  gchar* ip = g_inet_address_to_string(g_inet_socket_address_get_address(G_INET_SOCKET_ADDRESS(a)));
  std::string out = ip != nullptr ? ip : "";
  g_free(ip);
  return out;
}

}  // namespace

AravisCamera::AravisCamera(const AravisCameraOptions& options) : impl_(std::make_unique<Impl>()) {
  options.check();
  Impl& m = *impl_;
  m.options = options;
  m.label = "aravis camera '" + (options.device_id.empty() ? std::string("(first found)") : options.device_id) + "'";
  if (options.device_id.rfind("Fake", 0) == 0) arv_enable_interface("Fake");
  GError* err = nullptr;
  m.camera = arv_camera_new(options.device_id.empty() ? nullptr : options.device_id.c_str(), &err);
  if (m.camera == nullptr && err == nullptr) throw Error(m.label + ": cannot open the camera (not found)");
  m.check(err, "cannot open the camera");
  // A GigE Vision camera asked for by its id (or serial) is opened again by its address. By id,
  // Aravis keeps the interface through which discovery first heard it and streams to that
  // interface's address: a camera on 127.0.0.1 answers the broadcast of every interface, and its
  // frames, sent from a loopback socket to the host's other address, never came ("no complete
  // frame within 2 s", 3 runs of 3; by its address it streamed). By address, the route picks the
  // interface.
  if (const std::string address = gige_address(arv_camera_get_device(m.camera));
      !address.empty() && address != options.device_id) {
    g_clear_object(&m.camera);
    m.camera = arv_camera_new(address.c_str(), &err);
    if (m.camera == nullptr && err == nullptr) throw Error(m.label + ": cannot open the camera at " + address);
    m.check(err, "cannot open the camera at " + address);
    LOUPE_LOG(kDebug, m.label << ": opened by its address " << address);
  }
  m.device = arv_camera_get_device(m.camera);
  m.control_lost_handler = g_signal_connect(m.device, "control-lost", G_CALLBACK(&Impl::on_control_lost), &m);
  try {
    const char* vendor = arv_camera_get_vendor_name(m.camera, &err);
    m.check(err, "cannot read the vendor name");
    const char* model = arv_camera_get_model_name(m.camera, &err);
    m.check(err, "cannot read the model name");
    const char* id = arv_camera_get_device_id(m.camera, &err);
    m.check(err, "cannot read the device id");
    // The id asked for is the one the user knows; some devices report only a serial number.
    const std::string shown = !options.device_id.empty() ? options.device_id : (id ? id : "?");
    m.name = std::string("aravis:") + (vendor ? vendor : "?") + " " + (model ? model : "?") + " (" + shown + ")";
    arv_camera_set_acquisition_mode(m.camera, ARV_ACQUISITION_MODE_CONTINUOUS, &err);
    m.check(err, "cannot set continuous acquisition");
    set_pixel_format(options.pixel_format);
  } catch (...) {
    g_signal_handler_disconnect(m.device, m.control_lost_handler);
    g_clear_object(&m.camera);
    throw;
  }
  LOUPE_LOG(kInfo, "opened " << m.name);
}

AravisCamera::~AravisCamera() {
  Impl& m = *impl_;
  g_signal_handler_disconnect(m.device, m.control_lost_handler);
  if (m.control_lost.load() || m.timed_out) {
    // Aravis's own cleanup of a vanished GigE camera retries its commands (stop the stream
    // channel, release control) for about 8 s: let that run off the caller's thread.
    ArvStream* stream = std::exchange(m.stream, nullptr);
    ArvCamera* camera = std::exchange(m.camera, nullptr);
    std::thread([stream, camera] {
      if (stream != nullptr) g_object_unref(stream);
      g_object_unref(camera);
    }).detach();
    return;
  }
  m.stop();
  g_clear_object(&m.camera);
}

std::vector<std::string> AravisCamera::list_devices(bool include_fake) {
  if (include_fake) arv_enable_interface("Fake");
  arv_update_device_list();
  std::vector<std::string> ids;
  for (unsigned i = 0; i < arv_get_n_devices(); ++i) {
    if (const char* id = arv_get_device_id(i)) ids.emplace_back(id);
  }
  return ids;
}

std::string AravisCamera::name() const { return impl_->name; }

Frame AravisCamera::grab() {
  Impl& m = *impl_;
  if (m.control_lost.load()) throw Error(m.label + ": control of the camera was lost");
  m.start();
  m.drop_filled_buffers();
  const auto deadline = Clock::now() + std::chrono::duration<double>(m.options.timeout_s);
  while (true) {
    const auto left = std::chrono::duration_cast<std::chrono::microseconds>(deadline - Clock::now()).count();
    if (left <= 0) break;
    ArvBuffer* buffer = arv_stream_timeout_pop_buffer(
        m.stream, std::min<guint64>(kPopSliceUs, static_cast<guint64>(left)));
    if (m.control_lost.load()) {
      if (buffer != nullptr) arv_stream_push_buffer(m.stream, buffer);
      throw Error(m.label + ": control of the camera was lost during acquisition");
    }
    if (buffer == nullptr) continue;
    if (arv_buffer_get_status(buffer) != ARV_BUFFER_STATUS_SUCCESS) {
      ++m.incomplete;
      LOUPE_LOG(kDebug, m.label << ": skipped a buffer with status " << arv_buffer_get_status(buffer));
      arv_stream_push_buffer(m.stream, buffer);
      continue;
    }
    try {
      Frame frame = m.copy(buffer);
      arv_stream_push_buffer(m.stream, buffer);
      return frame;
    } catch (...) {
      arv_stream_push_buffer(m.stream, buffer);
      throw;
    }
  }
  m.timed_out = true;
  throw Error(m.label + ": no complete frame within " + fmt(m.options.timeout_s) +
              " s (camera disconnected, or exposure longer than the timeout)");
}

PixelFormat AravisCamera::pixel_format() const { return impl_->format; }

void AravisCamera::set_pixel_format(PixelFormat format) {
  Impl& m = *impl_;
  const ArvPixelFormat pf = to_arv(format);
  m.stop();
  GError* err = nullptr;
  arv_camera_set_pixel_format(m.camera, pf, &err);
  m.check(err, std::string("cannot set pixel format ") + to_string(format));
  const ArvPixelFormat now = arv_camera_get_pixel_format(m.camera, &err);
  m.check(err, "cannot read the pixel format");
  if (now != pf) throw Error(m.label + ": the camera did not accept pixel format " + to_string(format));
  m.format = format;
}

cv::Size AravisCamera::sensor_size() const {
  gint w = 0, h = 0;
  GError* err = nullptr;
  arv_camera_get_sensor_size(impl_->camera, &w, &h, &err);
  impl_->check(err, "cannot read the sensor size");
  return {w, h};
}

void AravisCamera::set_exposure_us(double exposure_us) {
  Impl& m = *impl_;
  GError* err = nullptr;
  double lo = 0, hi = 0;
  arv_camera_get_exposure_time_bounds(m.camera, &lo, &hi, &err);
  m.check(err, "cannot read the exposure range");
  m.check_bounds(exposure_us, lo, hi, "exposure (us)");
  if (arv_camera_is_exposure_auto_available(m.camera, nullptr)) {
    arv_camera_set_exposure_time_auto(m.camera, ARV_AUTO_OFF, &err);
    m.check(err, "cannot turn automatic exposure off");
  }
  arv_camera_set_exposure_time(m.camera, exposure_us, &err);
  m.check(err, "cannot set exposure to " + fmt(exposure_us) + " us");
}

double AravisCamera::exposure_us() const {
  GError* err = nullptr;
  const double v = arv_camera_get_exposure_time(impl_->camera, &err);
  impl_->check(err, "cannot read the exposure");
  return v;
}

void AravisCamera::set_gain_db(double gain_db) {
  Impl& m = *impl_;
  GError* err = nullptr;
  double lo = 0, hi = 0;
  arv_camera_get_gain_bounds(m.camera, &lo, &hi, &err);
  m.check(err, "cannot read the gain range");
  m.check_bounds(gain_db, lo, hi, "gain (dB)");
  if (arv_camera_is_gain_auto_available(m.camera, nullptr)) {
    arv_camera_set_gain_auto(m.camera, ARV_AUTO_OFF, &err);
    m.check(err, "cannot turn automatic gain off");
  }
  arv_camera_set_gain(m.camera, gain_db, &err);
  m.check(err, "cannot set gain to " + fmt(gain_db) + " dB");
}

double AravisCamera::gain_db() const {
  GError* err = nullptr;
  const double v = arv_camera_get_gain(impl_->camera, &err);
  impl_->check(err, "cannot read the gain");
  return v;
}

void AravisCamera::set_roi(const cv::Rect& roi) {
  Impl& m = *impl_;
  const cv::Size sensor = sensor_size();
  const cv::Rect r = roi.empty() ? cv::Rect({0, 0}, sensor) : roi;
  std::ostringstream text;
  text << "ROI " << r.x << "," << r.y << "," << r.width << "," << r.height;
  if (r.x < 0 || r.y < 0 || r.x + r.width > sensor.width || r.y + r.height > sensor.height) {
    throw Error(m.label + ": " + text.str() + " is outside the " + std::to_string(sensor.width) + "x" +
                std::to_string(sensor.height) + " sensor");
  }
  GError* err = nullptr;
  const std::pair<int, gint (*)(ArvCamera*, GError**)> increments[] = {
      {r.x, arv_camera_get_x_offset_increment}, {r.y, arv_camera_get_y_offset_increment},
      {r.width, arv_camera_get_width_increment}, {r.height, arv_camera_get_height_increment}};
  for (const auto& [value, get_increment] : increments) {
    const gint inc = get_increment(m.camera, &err);
    m.check(err, "cannot read the ROI increments");
    if (inc > 1 && value % inc != 0) {
      throw Error(m.label + ": " + text.str() + " does not fit the camera's increments (offset x/y, width, height "
                  "must be multiples of " + std::to_string(inc) + " here)");
    }
  }
  m.stop();
  arv_camera_set_region(m.camera, r.x, r.y, r.width, r.height, &err);
  m.check(err, "cannot set " + text.str());
  if (this->roi() != r) throw Error(m.label + ": the camera did not accept " + text.str());
}

cv::Rect AravisCamera::roi() const {
  gint x = 0, y = 0, w = 0, h = 0;
  GError* err = nullptr;
  arv_camera_get_region(impl_->camera, &x, &y, &w, &h, &err);
  impl_->check(err, "cannot read the ROI");
  return {x, y, w, h};
}

void AravisCamera::set_frame_rate_hz(double hz) {
  Impl& m = *impl_;
  GError* err = nullptr;
  double lo = 0, hi = 0;
  arv_camera_get_frame_rate_bounds(m.camera, &lo, &hi, &err);
  m.check(err, "cannot read the frame rate range");
  m.check_bounds(hz, lo, hi, "frame rate (Hz)");
  arv_camera_set_frame_rate(m.camera, hz, &err);
  m.check(err, "cannot set the frame rate to " + fmt(hz) + " Hz");
}

double AravisCamera::frame_rate_hz() const {
  GError* err = nullptr;
  const double v = arv_camera_get_frame_rate(impl_->camera, &err);
  impl_->check(err, "cannot read the frame rate");
  return v;
}

void AravisCamera::start_acquisition() { impl_->start(); }
void AravisCamera::stop_acquisition() { impl_->stop(); }
bool AravisCamera::acquiring() const { return impl_->acquiring; }
std::uint64_t AravisCamera::incomplete_frames() const { return impl_->incomplete; }

std::uint64_t AravisCamera::dropped_frames() const { return impl_->dropped; }

}  // namespace loupe::hw
