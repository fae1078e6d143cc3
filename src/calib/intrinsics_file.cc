#include "calib/intrinsics_file.h"

#include <array>
#include <chrono>
#include <cmath>
#include <ctime>
#include <opencv2/core/persistence.hpp>
#include <system_error>

#include "core/error.h"
#include "core/json_reader.h"

namespace loupe::calib {
namespace {

std::string utc_now() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

cv::Mat column(const std::vector<double>& v) {
  cv::Mat m(static_cast<int>(v.size()), 1, CV_64F);
  for (std::size_t i = 0; i < v.size(); ++i) m.at<double>(static_cast<int>(i)) = v[i];
  return m;
}

// Strings through write() rather than operator<<, which would read a leading '{' or '[' as the
// start of a structure.
void put(cv::FileStorage& fs, const std::string& key, const std::string& value) { fs.write(key, value); }

cv::Mat extrinsics_matrix(const IntrinsicsCalibration& c) {
  cv::Mat m(static_cast<int>(c.rvecs.size()), 6, CV_64F);
  for (int i = 0; i < m.rows; ++i) {
    for (int k = 0; k < 3; ++k) {
      m.at<double>(i, k) = c.rvecs[static_cast<std::size_t>(i)][k];
      m.at<double>(i, 3 + k) = c.tvecs[static_cast<std::size_t>(i)][k];
    }
  }
  return m;
}

// --- reading ---------------------------------------------------------------------------------

class Reader {
 public:
  explicit Reader(const std::filesystem::path& path) : file_(path.string()) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) throw Error(file_ + ": no such file");
    try {
      if (!fs_.open(file_, cv::FileStorage::READ)) throw Error(file_ + ": cannot open as OpenCV FileStorage YAML");
    } catch (const cv::Exception& e) {
      throw Error(file_ + ": not a valid OpenCV FileStorage file: " + e.msg);
    }
  }

  [[noreturn]] void fail(const std::string& key, const std::string& message) const {
    throw Error(file_ + ": " + key + ": " + message);
  }

  cv::FileNode node(const std::string& key) const {
    const cv::FileNode n = fs_[key];
    if (n.empty() || n.isNone()) fail(key, "missing required key");
    return n;
  }

  int positive_int(const std::string& key) const {
    const cv::FileNode n = node(key);
    if (!n.isInt()) fail(key, "expected an integer");
    const int v = static_cast<int>(n);
    if (v <= 0) fail(key, "expected a positive integer, got " + std::to_string(v));
    return v;
  }

  double real(const std::string& key) const {
    const cv::FileNode n = node(key);
    if (!n.isReal() && !n.isInt()) fail(key, "expected a number");
    const double v = static_cast<double>(n);
    if (!std::isfinite(v)) fail(key, "expected a finite number");
    return v;
  }

  cv::Mat matrix(const std::string& key) const {
    const cv::FileNode n = node(key);
    cv::Mat m;
    try {
      if (!n.isMap()) fail(key, "expected an !!opencv-matrix (rows, cols, dt, data)");
      n >> m;
    } catch (const cv::Exception& e) {
      fail(key, "expected an !!opencv-matrix: " + e.msg);
    }
    if (m.empty()) fail(key, "expected an !!opencv-matrix (rows, cols, dt, data)");
    if (m.channels() != 1) fail(key, "expected a single-channel matrix");
    m.convertTo(m, CV_64F);
    if (!cv::checkRange(m)) fail(key, "matrix has non-finite entries");
    return m;
  }

 private:
  std::string file_;
  cv::FileStorage fs_;
};

std::string shape(const cv::Mat& m) { return std::to_string(m.rows) + "x" + std::to_string(m.cols); }

}  // namespace

IntrinsicsFile load_intrinsics_yaml(const std::filesystem::path& path) {
  const Reader r(path);
  IntrinsicsFile f;
  f.image_width = r.positive_int("image_width");
  f.image_height = r.positive_int("image_height");
  const cv::Mat K = r.matrix("camera_matrix");
  if (K.rows != 3 || K.cols != 3) r.fail("camera_matrix", "expected a 3x3 matrix, got " + shape(K));
  if (K.at<double>(1, 0) != 0.0 || K.at<double>(2, 0) != 0.0 || K.at<double>(2, 1) != 0.0 ||
      K.at<double>(2, 2) != 1.0) {
    r.fail("camera_matrix", "expected an upper-triangular K with K[2][2] = 1");
  }
  if (!(K.at<double>(0, 0) > 0.0) || !(K.at<double>(1, 1) > 0.0)) {
    r.fail("camera_matrix", "focal lengths fx, fy must be > 0");
  }
  const cv::Mat d = r.matrix("distortion_coefficients");
  const int n = static_cast<int>(d.total());
  if ((d.rows != 1 && d.cols != 1) || (n != 4 && n != 5 && n != 8 && n != 12 && n != 14)) {
    r.fail("distortion_coefficients", "expected a vector of 4, 5, 8, 12 or 14 terms, got " + shape(d));
  }
  static const char* const kNames[] = {"k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6", "s1",
                                       "s2", "s3", "s4", "tau_x", "tau_y"};
  std::array<double, 5> dist{0, 0, 0, 0, 0};
  for (int i = 0; i < n; ++i) {
    const double v = d.at<double>(i);
    if (i < 5) {
      dist[static_cast<std::size_t>(i)] = v;
    } else if (v != 0.0) {
      r.fail("distortion_coefficients",
             std::string(kNames[i]) + " = " + std::to_string(v) +
                 " is not zero: the rational / thin-prism / tilted models are not supported (PinholeIntrinsics "
                 "holds k1, k2, p1, p2, k3)");
    }
  }
  Eigen::Matrix3d k;
  for (int row = 0; row < 3; ++row) {
    for (int col = 0; col < 3; ++col) k(row, col) = K.at<double>(row, col);
  }
  f.intrinsics = PinholeIntrinsics::from_K(k, dist);
  f.avg_reprojection_error = r.real("avg_reprojection_error");
  if (f.avg_reprojection_error < 0) r.fail("avg_reprojection_error", "must be >= 0");
  return f;
}

void write_intrinsics_yaml(const std::filesystem::path& path, const IntrinsicsRun& run) {
  const IntrinsicsCalibration& c = run.calibration;
  cv::FileStorage fs(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  put(fs, "calibration_time", utc_now());
  fs << "nframes" << static_cast<int>(run.views.size());
  fs << "image_width" << c.image_size.width;
  fs << "image_height" << c.image_size.height;
  fs << "board_width" << run.board_size.width;
  fs << "board_height" << run.board_size.height;
  fs.writeComment("square_size in mm; the translations of extrinsic_parameters too");
  fs << "square_size" << run.square_mm;
  if (run.options.fix_aspect) fs << "aspectRatio" << run.options.aspect_ratio;
  fs.writeComment("flags: " + run.options.describe_flags());
  fs << "flags" << c.flags;
  fs << "camera_matrix" << cv::Mat(c.camera_matrix);
  fs << "distortion_coefficients" << column(c.distortion);
  fs << "avg_reprojection_error" << c.rms_px;
  fs << "per_view_reprojection_errors" << column(c.per_view_rms_px);
  fs.writeComment("a set of 6-tuples (rotation vector + translation vector) for each view");
  fs << "extrinsic_parameters" << extrinsics_matrix(c);

  fs.writeComment("standard deviations (calibrateCameraExtended; 0 for fixed parameters)");
  fs << "intrinsics_std_deviations" << "{";
  fs << "fx" << c.std_deviations.fx << "fy" << c.std_deviations.fy;
  fs << "cx" << c.std_deviations.cx << "cy" << c.std_deviations.cy;
  fs << "distortion_coefficients" << column(c.std_deviations.distortion);
  fs << "}";
  fs.writeComment("OpenCV's order: fx, fy, cx, cy, k1, k2, p1, p2, k3, k4, k5, k6, s1, s2, s3, s4, tau_x, tau_y");
  fs << "std_deviations_intrinsics" << column(c.std_deviations.opencv);

  put(fs, "source", run.source);
  if (!run.detection.empty()) put(fs, "detection", run.detection);
  fs << "view_names" << "[";
  for (const CalibrationView& v : run.views) put(fs, "", v.name);
  fs << "]";
  fs << "failed_views" << "[";
  for (const FailedView& v : run.failed_views) {
    fs << "{";
    put(fs, "image", v.name);
    put(fs, "reason", v.reason);
    fs << "}";
  }
  fs << "]";
  if (run.hold_out) {
    const HoldOutCheck& h = *run.hold_out;
    std::vector<int> a(h.views_a.begin(), h.views_a.end()), b(h.views_b.begin(), h.views_b.end());
    fs.writeComment("hold-out: calibrations on the even and odd views; distances between their projections (px),");
    fs.writeComment("after the best-fitting rotation between the two camera frames (rotation_deg)");
    fs << "hold_out" << "{";
    fs << "views_a" << a << "views_b" << b;
    fs << "max_px" << h.max_px << "rms_px" << h.rms_px;
    fs << "samples" << h.samples << "not_inverted" << h.not_inverted;
    fs.writeComment("the same over the pixels inside at least one view's board");
    fs << "covered_max_px" << h.covered_max_px << "covered_rms_px" << h.covered_rms_px;
    fs << "covered_samples" << h.covered_samples;
    fs << "rotation_deg" << h.rotation_deg;
    fs << "camera_matrix_a" << cv::Mat(h.a.camera_matrix);
    fs << "distortion_coefficients_a" << column(h.a.distortion);
    fs << "avg_reprojection_error_a" << h.a.rms_px;
    fs << "camera_matrix_b" << cv::Mat(h.b.camera_matrix);
    fs << "distortion_coefficients_b" << column(h.b.distortion);
    fs << "avg_reprojection_error_b" << h.b.rms_px;
    fs << "}";
  } else {
    put(fs, "hold_out_skipped", run.hold_out_skipped);
  }
  const std::string text = fs.releaseAndGetString();
  std::error_code ec;
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path(), ec);
  write_file_atomically(path, text);
}

}  // namespace loupe::calib
