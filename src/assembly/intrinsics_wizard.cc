#include "assembly/intrinsics_wizard.h"

#include <algorithm>
#include <cmath>

#include "assembly/calibration_set_update.h"
#include "calib/calibration_set.h"
#include "calib/intrinsics_file.h"
#include "core/error.h"
#include "core/json_reader.h"
#include "tracking/line_extractor.h"

namespace loupe::assembly {

void IntrinsicsWizardOptions::check() const {
  board.check();
  detection.check();
  capture.check();
  solve.check();
  quality.check();
}

calib::BoardDetectionOptions wizard_detection_options(double square_px) {
  calib::BoardDetectionOptions o;
  o.find_max_side_px = 1024;
  o.subpix_half_window = std::clamp(static_cast<int>(std::lround(square_px / 3.0)), 3, 30);
  return o;
}

IntrinsicsWizard::IntrinsicsWizard(std::string camera, cv::Size image_size, IntrinsicsWizardOptions options)
    : camera_(std::move(camera)),
      image_size_(image_size),
      options_(std::move(options)),
      rule_(calib::inner_corner_pattern(options_.board), image_size, options_.capture) {
  if (image_size.width <= 0 || image_size.height <= 0) throw Error("calibration wizard: the camera has no image size");
  options_.check();
}

WizardFrame IntrinsicsWizard::feed(const hw::Frame& frame, bool force) {
  if (frame.image.empty()) throw Error("calibration wizard: camera '" + camera_ + "' delivered an empty frame");
  if (frame.image.size() != image_size_) {
    throw Error("calibration wizard: camera '" + camera_ + "' delivered " + std::to_string(frame.image.cols) + " x " +
                std::to_string(frame.image.rows) + " frames, expected " + std::to_string(image_size_.width) + " x " +
                std::to_string(image_size_.height) + " (is an ROI set?)");
  }
  const cv::Mat grey = tracking::to_grey8(frame.image, "calibration wizard: camera '" + camera_ + "'");
  WizardFrame out;
  out.detection = calib::detect_board(grey, options_.board, options_.detection);
  out.decision = rule_.feed(frame.timestamp_s, grey, out.detection, force);
  if (out.decision.capture) {
    ++captured_;
    WizardView v;
    v.name = "view " + std::to_string(captured_);
    v.view.name = v.name;
    v.view.object_points = out.detection.object_points;
    v.view.image_points = out.detection.image_points;
    v.params = out.decision.params;
    v.time_s = frame.timestamp_s;
    views_.push_back(std::move(v));
    out.captured = true;
  }
  return out;
}

void IntrinsicsWizard::drop(std::size_t index) {
  if (index >= views_.size()) {
    throw Error("calibration wizard: no view " + std::to_string(index + 1) + " (" + std::to_string(views_.size()) +
                " kept)");
  }
  rule_.drop(index);
  dropped_.emplace_back(index, views_[index]);
  views_.erase(views_.begin() + static_cast<std::ptrdiff_t>(index));
}

bool IntrinsicsWizard::undo() {
  if (dropped_.empty()) return false;
  auto [index, view] = dropped_.back();
  dropped_.pop_back();
  index = std::min(index, views_.size());
  views_.insert(views_.begin() + static_cast<std::ptrdiff_t>(index), view);
  // The rule keeps its views in capture order too: rebuild it in the same order.
  std::vector<calib::BoardViewParams> kept = rule_.kept();
  while (!rule_.kept().empty()) rule_.drop(rule_.kept().size() - 1);
  kept.insert(kept.begin() + static_cast<std::ptrdiff_t>(index), view.params);
  for (const auto& p : kept) rule_.keep(p);
  return true;
}

calib::CoverageBars IntrinsicsWizard::coverage() const {
  std::vector<calib::BoardViewParams> params;
  for (const auto& v : views_) params.push_back(v.params);
  return calib::coverage_bars(params);
}

cv::Mat IntrinsicsWizard::heat_map() const {
  std::vector<std::vector<cv::Point2f>> corners;
  for (const auto& v : views_) corners.push_back(v.view.image_points);
  return calib::corner_heat_map(corners, image_size_);
}

nlohmann::json IntrinsicsWizard::views_json() const {
  nlohmann::json j;
  j["camera"] = camera_;
  j["image_size"] = {image_size_.width, image_size_.height};
  j["board"] = {{"inner_corners", {options_.board.size.width, options_.board.size.height}},
                {"square_mm", options_.board.square_mm}};
  j["captured"] = captured_;
  j["views"] = nlohmann::json::array();
  for (const auto& v : views_) {
    nlohmann::json jv;
    jv["name"] = v.name;
    jv["time_s"] = v.time_s;
    jv["params"] = {v.params.x, v.params.y, v.params.size, v.params.skew};
    nlohmann::json obj = nlohmann::json::array(), img = nlohmann::json::array();
    for (const auto& p : v.view.object_points) obj.push_back({p.x, p.y, p.z});
    for (const auto& p : v.view.image_points) img.push_back({p.x, p.y});
    jv["object_points_mm"] = obj;
    jv["image_points_px"] = img;
    j["views"].push_back(jv);
  }
  return j;
}

void IntrinsicsWizard::restore(const nlohmann::json& j, const std::string& where) {
  // Through JsonNode, whose typed reads check type and range: a number no int holds (libFuzzer's
  // "image_size": [2448, 20e50]) was converted unchecked before, which is undefined behaviour.
  const JsonNode root(j, where, "");
  auto fail = [&](const std::string& what) -> void { throw Error(where + ": " + what); };
  if (root.at("camera").as_string() != camera_) fail("camera: views of another camera");
  const JsonNode size = root.at("image_size");
  if (size.at(std::size_t{0}).as_int() != image_size_.width || size.at(std::size_t{1}).as_int() != image_size_.height) {
    fail("image_size: views of another image size");
  }
  const JsonNode b = root.at("board");
  const JsonNode corners = b.at("inner_corners");
  if (corners.at(std::size_t{0}).as_int() != options_.board.size.width ||
      corners.at(std::size_t{1}).as_int() != options_.board.size.height ||
      std::abs(b.at("square_mm").as_double() - options_.board.square_mm) > 1e-9) {
    fail("board: views of another board");
  }
  // Points are kept as float: a coordinate beyond float's range is refused, not converted.
  const auto point = [](const JsonNode& n, std::size_t dims) {
    const std::vector<double> v = n.as_doubles(dims);
    for (double x : v) {
      if (!(std::abs(x) <= 1e30)) n.fail("coordinate out of range");
    }
    return v;
  };
  std::vector<WizardView> views;
  calib::CaptureRule rule(calib::inner_corner_pattern(options_.board), image_size_, options_.capture);
  for (const JsonNode& jv : root.at("views").items()) {
    WizardView v;
    v.name = jv.at("name").as_string();
    v.view.name = v.name;
    v.time_s = jv.at("time_s").as_double();
    const std::vector<double> p = jv.at("params").as_doubles(4);
    v.params = {p[0], p[1], p[2], p[3]};
    for (const JsonNode& o : jv.at("object_points_mm").items()) {
      const auto x = point(o, 3);
      v.view.object_points.emplace_back(static_cast<float>(x[0]), static_cast<float>(x[1]), static_cast<float>(x[2]));
    }
    for (const JsonNode& o : jv.at("image_points_px").items()) {
      const auto x = point(o, 2);
      v.view.image_points.emplace_back(static_cast<float>(x[0]), static_cast<float>(x[1]));
    }
    if (v.view.object_points.size() != v.view.image_points.size() || v.view.image_points.size() < 4) {
      fail("views: " + v.name + ": object and image points differ in count, or fewer than 4");
    }
    rule.keep(v.params);
    views.push_back(std::move(v));
  }
  views_ = std::move(views);
  rule_ = std::move(rule);
  dropped_.clear();
  const int captured = root.has("captured") ? root.at("captured").as_int() : 0;
  captured_ = std::max(captured, static_cast<int>(views_.size()));
}

void IntrinsicsWizard::set_solve_options(const calib::IntrinsicsCalibrationOptions& solve) {
  solve.check();
  options_.solve = solve;
}

IntrinsicsSolve IntrinsicsWizard::solve() const {
  if (views_.size() < 3) {
    throw Error("calibration wizard: " + std::to_string(views_.size()) +
                " views kept; Zhang's method needs at least 3 (capture " + std::to_string(3 - views_.size()) +
                " more)");
  }
  IntrinsicsSolve s;
  calib::IntrinsicsRun& run = s.run;
  run.source = options_.board.describe() + " (squares " + std::to_string(options_.board.square_mm) + " mm), camera " +
               camera_ + ", calibration wizard";
  run.detection = options_.detection.describe(options_.board.detector);
  run.board_size = options_.board.size;
  run.square_mm = options_.board.square_mm;
  for (const auto& v : views_) run.views.push_back(v.view);
  run.options = options_.solve;
  run.calibration = calib::calibrate_intrinsics(run.views, image_size_, run.options);
  if (run.views.size() >= 4) {
    try {
      run.hold_out = calib::hold_out_check(run.views, image_size_, run.options);
    } catch (const Error& e) {
      run.hold_out_skipped = e.what();
    }
  } else {
    run.hold_out_skipped = "needs at least 4 views (2 per half), have " + std::to_string(run.views.size());
  }
  s.coverage = coverage();
  s.quality = calib::intrinsics_quality(run.calibration, options_.quality);
  s.advice = calib::advise_intrinsics_options(s.coverage, run.calibration);
  return s;
}

std::vector<std::filesystem::path> save_intrinsics(const IntrinsicsSolve& solve, const std::string& camera,
                                                   const std::string& bench_name,
                                                   const std::filesystem::path& set_file) {
  if (!solve.quality.ready) {
    throw Error("calibration wizard: not saved: the calibration of " + camera + " is not good enough yet (" +
                solve.quality.reason + ")");
  }
  const calib::IntrinsicsCalibration& c = solve.run.calibration;
  calib::CameraIntrinsicsEntry entry;
  entry.intrinsics = c.intrinsics();
  entry.image_width = c.image_size.width;
  entry.image_height = c.image_size.height;
  entry.avg_reprojection_error_px = c.rms_px;
  const std::filesystem::path dir = set_file.parent_path();
  const std::filesystem::path opencv_file = dir / (camera + "_intrinsics.yml");
  const std::filesystem::path ros_file = dir / (camera + "_camera_info.yaml");
  try {
    update_calibration_set(set_file, bench_name, [&](calib::CalibrationSet& set) {
      // The side files first: if one cannot be written the set keeps its old entry.
      calib::write_intrinsics_yaml(opencv_file, solve.run);
      calib::write_ros_camera_info_yaml(ros_file, camera, entry.intrinsics, c.image_size);
      set.camera_or_add(camera).intrinsics = entry;
    });
  } catch (const Error& e) {
    throw Error(std::string("calibration wizard: ") + e.what());
  }
  return {set_file, opencv_file, ros_file};
}

}  // namespace loupe::assembly
