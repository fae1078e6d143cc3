#include "calib/calibration_set.h"

#include <chrono>
#include <cmath>
#include <ctime>
#include <fstream>
#include <sstream>
#include <opencv2/core.hpp>
#include <regex>
#include <set>

#include "calib/file_storage_reading.h"
#include "core/error.h"
#include "core/json_reader.h"

namespace loupe::calib {
namespace {

// ---------------------------------------------------------------- writing
cv::Mat to_mat(const Eigen::MatrixXd& m) {
  cv::Mat out(static_cast<int>(m.rows()), static_cast<int>(m.cols()), CV_64F);
  for (int r = 0; r < out.rows; ++r) {
    for (int c = 0; c < out.cols; ++c) out.at<double>(r, c) = m(r, c);
  }
  return out;
}

void write_intrinsics(cv::FileStorage& fs, const CameraIntrinsicsEntry& e) {
  fs << "intrinsics" << "{";
  fs << "image_width" << e.image_width << "image_height" << e.image_height;
  fs << "camera_matrix" << to_mat(e.intrinsics.K());
  Eigen::VectorXd d(5);
  for (int i = 0; i < 5; ++i) d[i] = e.intrinsics.distortion[static_cast<std::size_t>(i)];
  fs << "distortion_coefficients" << to_mat(d);
  fs << "avg_reprojection_error" << e.avg_reprojection_error_px;
  fs << "}";
}

void write_virtual(cv::FileStorage& fs, const VirtualCameraEntry& e) {
  fs << "virtual" << "{";
  fs << "cam_from_world_mm" << to_mat(e.cam_from_world.matrix());
  fs << "camera_matrix" << to_mat(e.K);
  fs << "psi_eye_mm" << to_mat(e.psi.eye);
  fs << "psi_alpha_rad" << e.psi.alpha << "psi_beta_rad" << e.psi.beta << "psi_gamma_rad" << e.psi.gamma;
  fs << "psi_alpha_x_px" << e.psi.alpha_x << "psi_alpha_y_px" << e.psi.alpha_y << "psi_s_px" << e.psi.s;
  fs << "psi_u0_px" << e.u0_px << "psi_v0_px" << e.v0_px;
  fs << "residual_px" << e.residual_px;
  if (e.check_point_error_px) fs << "check_point_error_px" << *e.check_point_error_px;
  fs << "}";
}

void write_jacobians(cv::FileStorage& fs, const ImageJacobiansEntry& j) {
  fs << "jacobians" << "{";
  fs << "J1_rad_per_rad" << to_mat(j.J1) << "J1_rms_residual_rad" << j.J1_rms_residual_rad << "J1_samples"
     << j.J1_samples;
  fs << "J2_px_per_mm" << to_mat(j.J2) << "J2_rms_residual_px" << j.J2_rms_residual_px << "J2_samples" << j.J2_samples;
  fs << "J3_px_per_mm" << to_mat(j.J3) << "J3_rms_residual_px" << j.J3_rms_residual_px << "J3_samples" << j.J3_samples;
  fs << "V2" << to_mat(j.V2) << "V3" << to_mat(j.V3) << "V2_prime" << to_mat(j.V2_prime) << "V3_prime"
     << to_mat(j.V3_prime);
  fs << "}";
}

// ---------------------------------------------------------------- reading
// A FileNode with the file name and key path it came from, for the messages.
class Node {
 public:
  Node(cv::FileNode node, std::string file, std::string path)
      : node_(std::move(node)), file_(std::move(file)), path_(std::move(path)) {}

  [[noreturn]] void fail(const std::string& message) const {
    throw Error(file_ + ": " + (path_.empty() ? std::string("<root>") : path_) + ": " + message);
  }
  std::string child_path(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

  bool has(const std::string& key) const { return node_.isMap() && !node_[key].empty() && !node_[key].isNone(); }

  Node at(const std::string& key) const {
    if (!node_.isMap()) fail("expected a map");
    if (!has(key)) {
      // A key with the same stem but another unit is a unit error: say so.
      std::string hint;
      const std::string stem = key.substr(0, key.find('_'));
      for (const auto& k : node_.keys()) {
        if (k != key && k.rfind(stem + "_", 0) == 0 && key.find('_') != std::string::npos) hint += " " + k;
      }
      Node(node_, file_, child_path(key))
          .fail("missing" + (hint.empty() ? std::string() : " (found" + hint + ": wrong unit? expected the key " + key + ")"));
    }
    return Node(node_[key], file_, child_path(key));
  }

  double as_double() const {
    if (!node_.isReal() && !node_.isInt()) fail("expected a number");
    const double v = static_cast<double>(node_);
    if (!std::isfinite(v)) fail("expected a finite number");
    return v;
  }
  int as_int() const {
    if (!node_.isInt()) fail("expected an integer");
    return static_cast<int>(node_);
  }
  std::string as_string() const {
    if (!node_.isString()) fail("expected a string");
    return static_cast<std::string>(node_);
  }
  Eigen::MatrixXd as_matrix(int rows, int cols) const {
    if (!node_.isMap() || node_["rows"].empty() || node_["cols"].empty() || node_["data"].empty()) {
      fail("expected a " + std::to_string(rows) + "x" + std::to_string(cols) + " matrix (!!opencv-matrix)");
    }
    cv::Mat m;
    try {
      m = read_opencv_matrix(node_);
    } catch (const std::exception& e) {
      fail(e.what());
    }
    if (m.rows != rows || m.cols != cols) {
      fail("expected a " + std::to_string(rows) + "x" + std::to_string(cols) + " matrix, got " +
           std::to_string(m.rows) + "x" + std::to_string(m.cols));
    }
    m.convertTo(m, CV_64F);
    Eigen::MatrixXd out(rows, cols);
    for (int r = 0; r < rows; ++r) {
      for (int c = 0; c < cols; ++c) {
        out(r, c) = m.at<double>(r, c);
        if (!std::isfinite(out(r, c))) fail("non-finite matrix entry");
      }
    }
    return out;
  }
  std::vector<Node> items() const {
    if (!node_.isSeq()) fail("expected a sequence");
    std::vector<Node> out;
    for (int i = 0; i < static_cast<int>(node_.size()); ++i) {
      out.emplace_back(node_[i], file_, path_ + "[" + std::to_string(i) + "]");
    }
    return out;
  }
  const std::string& file() const { return file_; }
  const std::string& path() const { return path_; }

 private:
  cv::FileNode node_;
  std::string file_;
  std::string path_;
};

void check_camera_matrix(const Eigen::Matrix3d& k, const std::string& where) {
  if (!(k(0, 0) > 0.0 && k(1, 1) > 0.0)) throw Error(where + ": fx and fy must be positive (px)");
  if (k(1, 0) != 0.0 || k(2, 0) != 0.0 || k(2, 1) != 0.0 || k(2, 2) != 1.0) {
    throw Error(where + ": expected an upper-triangular camera matrix [fx s cx; 0 fy cy; 0 0 1]");
  }
}

void check_rigid(const Eigen::Matrix4d& t, const std::string& where) {
  const Eigen::Matrix3d r = t.topLeftCorner<3, 3>();
  if ((r.transpose() * r - Eigen::Matrix3d::Identity()).norm() > 1e-6 || r.determinant() < 0.0 ||
      (t.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 0.0) {
    throw Error(where + ": expected a rigid transform (orthonormal rotation, last row 0 0 0 1)");
  }
}

void check_nonnegative(double v, const std::string& where) {
  if (!(v >= 0.0 && std::isfinite(v))) throw Error(where + ": expected a finite value >= 0");
}

CameraIntrinsicsEntry read_intrinsics(const Node& n) {
  CameraIntrinsicsEntry e;
  e.image_width = n.at("image_width").as_int();
  e.image_height = n.at("image_height").as_int();
  if (e.image_width <= 0) n.at("image_width").fail("must be positive");
  if (e.image_height <= 0) n.at("image_height").fail("must be positive");
  const Node km = n.at("camera_matrix");
  const Eigen::Matrix3d k = km.as_matrix(3, 3);
  check_camera_matrix(k, km.file() + ": " + km.path());
  const Node dn = n.at("distortion_coefficients");
  Eigen::MatrixXd d;
  try {
    d = dn.as_matrix(5, 1);
  } catch (const Error&) {
    d = dn.as_matrix(1, 5).transpose();  // OpenCV writes either orientation
  }
  std::array<double, 5> dist{};
  for (int i = 0; i < 5; ++i) dist[static_cast<std::size_t>(i)] = d(i, 0);
  e.intrinsics = PinholeIntrinsics::from_K(k, dist);
  e.avg_reprojection_error_px = n.at("avg_reprojection_error").as_double();
  check_nonnegative(e.avg_reprojection_error_px, n.file() + ": " + n.child_path("avg_reprojection_error"));
  return e;
}

VirtualCameraEntry read_virtual(const Node& n) {
  VirtualCameraEntry e;
  const Node tn = n.at("cam_from_world_mm");
  const Eigen::Matrix4d t = tn.as_matrix(4, 4);
  check_rigid(t, tn.file() + ": " + tn.path());
  e.cam_from_world.matrix() = t;
  const Node km = n.at("camera_matrix");
  e.K = km.as_matrix(3, 3);
  check_camera_matrix(e.K, km.file() + ": " + km.path());
  e.psi.eye = n.at("psi_eye_mm").as_matrix(3, 1);
  e.psi.alpha = n.at("psi_alpha_rad").as_double();
  e.psi.beta = n.at("psi_beta_rad").as_double();
  e.psi.gamma = n.at("psi_gamma_rad").as_double();
  e.psi.alpha_x = n.at("psi_alpha_x_px").as_double();
  e.psi.alpha_y = n.at("psi_alpha_y_px").as_double();
  e.psi.s = n.at("psi_s_px").as_double();
  e.u0_px = n.at("psi_u0_px").as_double();
  e.v0_px = n.at("psi_v0_px").as_double();
  if (!(e.psi.alpha_x > 0.0)) n.at("psi_alpha_x_px").fail("must be positive");
  if (!(e.psi.alpha_y > 0.0)) n.at("psi_alpha_y_px").fail("must be positive");
  e.residual_px = n.at("residual_px").as_double();
  check_nonnegative(e.residual_px, n.file() + ": " + n.child_path("residual_px"));
  if (n.has("check_point_error_px")) {
    e.check_point_error_px = n.at("check_point_error_px").as_double();
    check_nonnegative(*e.check_point_error_px, n.file() + ": " + n.child_path("check_point_error_px"));
  }
  return e;
}

ImageJacobiansEntry read_jacobians(const Node& n) {
  ImageJacobiansEntry j;
  j.J1 = n.at("J1_rad_per_rad").as_matrix(3, 3);
  j.J2 = n.at("J2_px_per_mm").as_matrix(2, 3);
  j.J3 = n.at("J3_px_per_mm").as_matrix(4, 3);
  const std::pair<const char*, double*> rms[] = {{"J1_rms_residual_rad", &j.J1_rms_residual_rad},
                                                 {"J2_rms_residual_px", &j.J2_rms_residual_px},
                                                 {"J3_rms_residual_px", &j.J3_rms_residual_px}};
  for (const auto& [key, value] : rms) {
    *value = n.at(key).as_double();
    check_nonnegative(*value, n.file() + ": " + n.child_path(key));
  }
  const std::pair<const char*, int*> samples[] = {
      {"J1_samples", &j.J1_samples}, {"J2_samples", &j.J2_samples}, {"J3_samples", &j.J3_samples}};
  for (const auto& [key, value] : samples) {
    *value = n.at(key).as_int();
    if (*value < 0) n.at(key).fail("must be >= 0");
  }
  j.V2 = n.at("V2").as_matrix(3, 1);
  j.V3 = n.at("V3").as_matrix(3, 1);
  j.V2_prime = n.at("V2_prime").as_matrix(2, 1);
  j.V3_prime = n.at("V3_prime").as_matrix(2, 1);
  return j;
}

bool valid_timestamp(const std::string& s) {
  static const std::regex re(R"(^\d{4}-\d{2}-\d{2}T\d{2}:\d{2}:\d{2}Z$)");
  return std::regex_match(s, re);
}

}  // namespace

const CameraCalibration& CalibrationSet::camera(const std::string& name) const {
  std::string names;
  for (const auto& c : cameras) {
    if (c.name == name) return c;
    names += (names.empty() ? "" : ", ") + c.name;
  }
  throw Error("calibration set: no camera '" + name + "' (it has: " + (names.empty() ? "none" : names) + ")");
}

CameraCalibration& CalibrationSet::camera_or_add(const std::string& name) {
  for (auto& c : cameras) {
    if (c.name == name) return c;
  }
  cameras.push_back({name, std::nullopt, std::nullopt});
  return cameras.back();
}

std::string utc_timestamp_now() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

void validate_calibration_set(const CalibrationSet& set, const std::string& where) {
  if (set.format_version != kCalibrationSetFormatVersion) {
    throw Error(where + ": format_version: " + std::to_string(set.format_version) + " is not supported (this loupe reads " +
                std::to_string(kCalibrationSetFormatVersion) + ")");
  }
  if (!set.created_utc.empty() && !valid_timestamp(set.created_utc)) {
    throw Error(where + ": created_utc: expected YYYY-MM-DDTHH:MM:SSZ, got '" + set.created_utc + "'");
  }
  std::set<std::string> names;
  for (std::size_t i = 0; i < set.cameras.size(); ++i) {
    const CameraCalibration& c = set.cameras[i];
    const std::string key = where + ": cameras[" + std::to_string(i) + "]";
    if (c.name.empty()) throw Error(key + ".name: empty");
    if (!names.insert(c.name).second) throw Error(key + ".name: camera '" + c.name + "' appears twice");
    if (c.intrinsics) {
      if (c.intrinsics->image_width <= 0 || c.intrinsics->image_height <= 0) {
        throw Error(key + ".intrinsics: image size must be positive");
      }
      check_camera_matrix(c.intrinsics->intrinsics.K(), key + ".intrinsics.camera_matrix");
      check_nonnegative(c.intrinsics->avg_reprojection_error_px, key + ".intrinsics.avg_reprojection_error");
    }
    if (c.virtual_camera) {
      check_rigid(c.virtual_camera->cam_from_world.matrix(), key + ".virtual.cam_from_world_mm");
      check_camera_matrix(c.virtual_camera->K, key + ".virtual.camera_matrix");
      if (!c.virtual_camera->psi.vector().allFinite()) throw Error(key + ".virtual: psi not finite");
      check_nonnegative(c.virtual_camera->residual_px, key + ".virtual.residual_px");
    }
  }
  if (set.jacobians) {
    const ImageJacobiansEntry& j = *set.jacobians;
    if (!j.J1.allFinite() || !j.J2.allFinite() || !j.J3.allFinite() || !j.V2.allFinite() || !j.V3.allFinite() ||
        !j.V2_prime.allFinite() || !j.V3_prime.allFinite()) {
      throw Error(where + ": jacobians: non-finite entries");
    }
    if (j.J1_samples < 0 || j.J2_samples < 0 || j.J3_samples < 0) throw Error(where + ": jacobians: negative sample count");
  }
}

std::string calibration_set_to_yaml(const CalibrationSet& set_in) {
  CalibrationSet set = set_in;
  if (set.created_utc.empty()) set.created_utc = utc_timestamp_now();
  validate_calibration_set(set, "calibration set");
  cv::FileStorage fs(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  fs << "format_version" << set.format_version;
  fs << "bench_name" << set.bench_name;
  fs << "created_utc" << set.created_utc;
  fs << "cameras" << "[";
  for (const CameraCalibration& c : set.cameras) {
    fs << "{";
    fs << "name" << c.name;
    if (c.intrinsics) write_intrinsics(fs, *c.intrinsics);
    if (c.virtual_camera) write_virtual(fs, *c.virtual_camera);
    fs << "}";
  }
  fs << "]";
  if (set.jacobians) write_jacobians(fs, *set.jacobians);
  return fs.releaseAndGetString();
}

void save_calibration_set(const CalibrationSet& set, const std::filesystem::path& file) {
  const std::string text = calibration_set_to_yaml(set);
  write_file_atomically(file, text);
}

namespace {

CalibrationSet read_calibration_set(const std::string& yaml, const std::string& name) {
  try {
    check_single_yaml_document(yaml);
  } catch (const std::runtime_error& e) {
    throw Error(name + ": not a readable OpenCV YAML file: " + e.what());
  }
  cv::FileStorage fs;
  fs.open(yaml, cv::FileStorage::READ | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  if (!fs.isOpened()) throw Error(name + ": not a readable OpenCV YAML file");
  const Node root(fs.root(), name, "");
  CalibrationSet set;
  set.format_version = root.at("format_version").as_int();
  if (set.format_version != kCalibrationSetFormatVersion) {
    root.at("format_version").fail(std::to_string(set.format_version) + " is not supported (this loupe reads " +
                                   std::to_string(kCalibrationSetFormatVersion) + ")");
  }
  set.bench_name = root.at("bench_name").as_string();
  set.created_utc = root.at("created_utc").as_string();
  if (!valid_timestamp(set.created_utc)) root.at("created_utc").fail("expected YYYY-MM-DDTHH:MM:SSZ");
  for (const Node& c : root.at("cameras").items()) {
    CameraCalibration cam;
    cam.name = c.at("name").as_string();
    if (c.has("intrinsics")) cam.intrinsics = read_intrinsics(c.at("intrinsics"));
    if (c.has("virtual")) cam.virtual_camera = read_virtual(c.at("virtual"));
    set.cameras.push_back(cam);
  }
  if (root.has("jacobians")) set.jacobians = read_jacobians(root.at("jacobians"));
  validate_calibration_set(set, name);
  return set;
}

}  // namespace

CalibrationSet calibration_set_from_yaml(const std::string& yaml, const std::string& name) {
  try {
    return read_calibration_set(yaml, name);
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    // OpenCV's YAML parser throws for some malformed files (cv::Exception, and a std::length_error
    // that it rethrows): the file is refused, named, never a crash of the caller.
    throw Error(name + ": not a readable OpenCV YAML file: " + file_storage_error_reason(e));
  }
}

CalibrationSet load_calibration_set(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error(file.string() + ": cannot open file");
  std::stringstream text;
  text << in.rdbuf();
  return calibration_set_from_yaml(text.str(), file.string());
}

}  // namespace loupe::calib
