#include "assembly/align000_procedure.h"

#include "assembly/confirmed_move.h"
#include "assembly/line_median.h"
#include "assembly/silhouette_pair.h"

#include <algorithm>
#include <cmath>
#include <Eigen/SVD>
#include <opencv2/imgproc.hpp>

#include "assembly/jacobian_calibration_run.h"
#include "calib/calibration_set.h"
#include "core/error.h"
#include "hw/simulated_bench.h"
#include "tracking/coaxial_feature_lines_000.h"
#include "tracking/feature_lines_000.h"
#include "tracking/position_error_000.h"

namespace loupe::assembly {
namespace {

nlohmann::json line_json(const tracking::ExtractedLine& l) {
  return {{"A", l.line.a},
          {"B", l.line.b},
          {"C", l.line.c},
          {"angle_deg", rad_to_deg(l.line.angle())},
          {"p1", {l.p1.x(), l.p1.y()}},
          {"p2", {l.p2.x(), l.p2.y()}},
          {"confidence", l.confidence},
          {"rms_residual_px", l.rms_residual_px}};
}

nlohmann::json vec_json(const Eigen::VectorXd& v) {
  nlohmann::json j = nlohmann::json::array();
  for (int i = 0; i < v.size(); ++i) j.push_back(v(i));
  return j;
}

bool carries(const hw::StageConfig& stage, const std::string& model) {
  return std::find(stage.carries_models.begin(), stage.carries_models.end(), model) != stage.carries_models.end();
}

const hw::StageConfig& stage_with_role(const hw::BenchConfig& config, hw::StageRole role, const std::string& what) {
  for (const auto& s : config.stages) {
    if (s.role == role) return s;
  }
  throw Error("align000: the bench '" + config.name + "' has no " + what);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Calibration and options

Align000Calibration Align000Calibration::from_set(const calib::CalibrationSet& set) {
  Align000Calibration c;
  if (!set.jacobians) return c;
  const calib::ImageJacobiansEntry& j = *set.jacobians;
  if (!j.J1.isZero()) c.j1 = j.J1;
  if (!j.J2.isZero()) c.j2 = j.J2;
  if (!j.J3.isZero()) c.j3 = j.J3;
  if (!j.V2_prime.isZero()) c.v2_prime = j.V2_prime;
  if (!j.V3_prime.isZero()) c.v3_prime = j.V3_prime;
  return c;
}

Align000Calibration Align000Calibration::from_run(const JacobianCalibrationResult& r) {
  Align000Calibration c;
  if (!r.j1.isZero()) c.j1 = r.j1;
  if (!r.j2.isZero()) c.j2 = r.j2;
  if (!r.j3.isZero()) c.j3 = r.j3;
  c.v2_prime = r.v2_prime;
  c.v3_prime = r.v3_prime;
  return c;
}

std::vector<std::string> Align000Calibration::missing() const {
  std::vector<std::string> m;
  if (!j1) m.push_back("J1");
  if (!j2) m.push_back("J2");
  if (!j3) m.push_back("J3");
  if (!v2_prime) m.push_back("V2'");
  if (!v3_prime) m.push_back("V3'");
  return m;
}

Align000Options Align000Options::paper() { return {}; }

Align000Options Align000Options::fast() {
  Align000Options o;
  o.orientation_gains = {0.0, 1.0};
  o.position_gains = {0.0, 1.0};
  // The orientation estimates (line angles good to a few hundredths of a degree) scatter by
  // about 0.02 deg from cycle to cycle: a tighter threshold would chase that.
  o.coarse_threshold_rad = deg_to_rad(0.03);
  // One manipulator step: below it the stage cannot follow (and its 2 um backlash makes a
  // reversal cost two steps).
  o.position_threshold_mm = 0.001;
  o.frames_per_cycle = 3;
  o.coarse_c1_median = true;
  o.coaxial_feature_lines = true;
  o.fine_corners_at_model_width = true;
  return o;
}

void Align000Options::check() const {
  orientation_gains.check("align000: orientation gains (Kp1, Ki1)");
  position_gains.check("align000: position gains (Kp3, Ki3)");
  if (!(coarse_threshold_rad > 0)) throw Error("align000: coarse_threshold must be > 0");
  if (!(fine_epsilon_rad > 0)) throw Error("align000: fine epsilon must be > 0");
  if (!(position_threshold_mm > 0)) throw Error("align000: position_threshold must be > 0");
  if (max_coarse_cycles < 1 || max_fine_cycles < 1 || max_position_cycles < 1) {
    throw Error("align000: cycle budgets must be >= 1");
  }
  if (!(insertion_fraction >= 0 && insertion_fraction <= 0.5)) throw Error("align000: insertion_fraction must be in [0, 0.5]");
  if (!(b_length_mm > 0)) throw Error("align000: b_length_mm must be > 0");
  if (!(move_time_factor >= 1) || !(move_time_margin_s >= 0)) throw Error("align000: move time factor must be >= 1, margin >= 0");
  if (!(target_tolerance_steps >= 0.5)) throw Error("align000: target_tolerance_steps must be >= 0.5");
  if (!(max_insertion_tilt_deg > 0 && max_insertion_tilt_deg < 10)) throw Error("align000: max_insertion_tilt_deg must be in (0, 10)");
  if (!(focus_probe_mm >= 0 && focus_probe_mm <= 2)) throw Error("align000: focus_probe_mm must be in [0, 2]");
  if (frames_per_cycle < 1 || frames_per_cycle > 15 || insertion_frames < 1 || insertion_frames > 15 ||
      focus_probe_frames < 1 || focus_probe_frames > 15) {
    throw Error("align000: frames_per_cycle, insertion_frames and focus_probe_frames must be in [1, 15]");
  }
  if (!(insertion_step_mm > 0) || !(insertion_tolerance_mm > 0) || !(insertion_visible_margin_mm >= 0) ||
      !(insertion_min_visible_mm > 0.2) || insertion_extra_cycles < 1) {
    throw Error("align000: insertion step and tolerance must be > 0, the visible lever > 0.2 mm, extra cycles >= 1");
  }
  shift_search.check();
  if (fine_sign != 1.0 && fine_sign != -1.0) throw Error("align000: fine_sign must be +1 or -1");
  if (geometry.side_cameras.size() != 2) throw Error("align000: the geometry needs exactly two side cameras");
  fine.check();
}

// ---------------------------------------------------------------------------------------------
// Construction

Align000Procedure::Align000Procedure(hw::Bench& bench, const hw::BenchConfig& config,
                                     const Align000Calibration& calibration, Session* session,
                                     Align000Options options)
    : bench_(bench), config_(config), calibration_(calibration), options_(std::move(options)),
      log_(session, *this) {
  options_.check();
  options_.fine.epsilon_rad = options_.fine_epsilon_rad;
  if (bench_.simulated()) simulated_ = dynamic_cast<const hw::SimulatedBench*>(&bench_);

  const hw::StageConfig& platform = stage_with_role(config_, hw::StageRole::kRotationPlatform, "rotation platform");
  const hw::StageConfig& manipulator = stage_with_role(config_, hw::StageRole::kManipulator, "manipulator");
  if (platform.axes.size() != 3) throw Error("align000: the rotation platform '" + platform.name + "' needs 3 axes");
  if (manipulator.axes.size() != 3) throw Error("align000: the manipulator '" + manipulator.name + "' needs 3 axes");
  const std::string& a = options_.geometry.model_a;
  const std::string& b = options_.geometry.model_b;
  if (carries(platform, b)) {
    platform_sign_ = -1.0;
  } else if (carries(platform, a)) {
    platform_sign_ = 1.0;
  } else {
    throw Error("align000: the rotation platform '" + platform.name + "' carries neither " + a + " nor " + b);
  }
  if (carries(manipulator, b)) {
    manipulator_sign_ = -1.0;
  } else {
    throw Error("align000: the manipulator '" + manipulator.name + "' must carry " + b + " (it moves B out of view)");
  }
  double best_z = -1.0;
  for (const auto& ax : platform.axes) {
    platform_axes_.push_back(ax.drive.name);
    if (std::abs(ax.direction.z()) > best_z) {
      best_z = std::abs(ax.direction.z());
      rz_axis_ = ax.drive.name;
      rz_sign_ = ax.direction.z() >= 0 ? 1.0 : -1.0;
    }
  }
  for (const auto& ax : manipulator.axes) manipulator_axes_.push_back(ax.drive.name);
  cam1_ = options_.geometry.top_camera;
  cam2_ = options_.geometry.side_cameras[0];
  cam3_ = options_.geometry.side_cameras[1];
  for (const auto& s : config_.stages) {
    for (const auto& ax : s.axes) {
      initial_[ax.drive.name] = ax.drive.initial_position;
      max_speed_[ax.drive.name] = ax.drive.max_speed;
      resolution_[ax.drive.name] = ax.drive.resolution;
    }
    if (s.role == hw::StageRole::kFocusDrive && std::find(s.carries_cameras.begin(), s.carries_cameras.end(), cam1_) != s.carries_cameras.end()) {
      if (s.axes.size() != 1) throw Error("align000: the focus drive '" + s.name + "' of " + cam1_ + " needs one axis");
      focus_axis_ = s.axes[0].drive.name;
    }
  }
  if (focus_axis_.empty()) throw Error("align000: the bench has no focus drive carrying " + cam1_);
  for (const std::string& cam : {cam1_, cam2_, cam3_}) {
    if (!config_.nominal.has_camera(cam)) throw Error("align000: the bench has no camera '" + cam + "'");
  }
}

// ---------------------------------------------------------------------------------------------
// Helpers

std::map<std::string, double> Align000Procedure::travel() const {
  std::map<std::string, double> t;
  for (const auto& [axis, initial] : initial_) t[axis] = bench_.motion().status(axis).target - initial;
  return t;
}

Scene Align000Procedure::nominal_now() const { return nominal_scene_after(config_, travel()); }

std::optional<nlohmann::json> Align000Procedure::truth_json() const {
  if (!simulated_) return std::nullopt;
  nlohmann::json j = to_json(alignment_error(simulated_->world().true_scene()));
  j["time_s"] = simulated_->world().clock().now_s();
  return j;
}

std::optional<AlignmentError> Align000Procedure::truth_now() const {
  if (!simulated_) return std::nullopt;
  return alignment_error(simulated_->world().true_scene());
}

void Align000Procedure::log_estimate(const std::string& what, const nlohmann::json& errors, nlohmann::json extra) {
  record_estimate(log_, what, errors, extra, truth_json());
}

const Line2d& Align000Procedure::line(const Lines& lines, const std::string& name) const {
  const auto it = lines.find(name);
  if (it == lines.end()) throw Error("align000: line " + name + " was not measured");
  return it->second.line;
}

Align000Procedure::Images Align000Procedure::grab_all() { return grab({cam1_, cam2_, cam3_}); }

Align000Procedure::Images Align000Procedure::grab(const std::vector<std::string>& cameras) {
  Images images;
  for (const std::string& cam : cameras) {
    hw::Frame frame = bench_.camera(cam).grab();
    if (frame.image.empty()) throw Error("camera '" + cam + "' delivered an empty frame");
    observe_frame(cam, frame.image);
    images.by_camera[cam] = frame.image;
  }
  return images;
}

Align000Procedure::Lines Align000Procedure::measure(const Images& images, const std::vector<PredictedLine>& predicted,
                                                    const std::string& what,
                                                    const std::map<std::string, Eigen::Vector2d>& shifts) {
  Lines found;
  std::string missing;
  std::vector<FeatureLineShown> shown;
  nlohmann::json lines = nlohmann::json::object();
  nlohmann::json lines_missed = nlohmann::json::object();
  for (const auto& [cam, image] : images.by_camera) {
    auto of_cam = lines_of_camera(predicted, cam);
    if (of_cam.empty()) continue;
    if (const auto it = shifts.find(cam); it != shifts.end()) of_cam = shift_predictions(of_cam, it->second);
    std::vector<MeasuredLine> measured = measure_lines(image, of_cam, options_.features);
    fit_silhouette_pairs(measured, options_.geometry.side_cameras);
    for (const MeasuredLine& m : measured) {
      FeatureLineShown f{cam, m.predicted.name, m.predicted.p1, m.predicted.p2, m.found.has_value(), {0, 0}, {0, 0}};
      if (m.found) {
        f.found_p1 = m.found->p1;
        f.found_p2 = m.found->p2;
      }
      shown.push_back(f);
      if (m.found) {
        found[m.predicted.name] = *m.found;
        lines[m.predicted.name] = line_json(*m.found);
      } else if (cam == cam1_ && m.predicted.name.size() >= 3 && m.predicted.name[0] == 'L' &&
                 (m.predicted.name[2] == 'b' || m.predicted.name[2] == 'p' || m.predicted.name[2] == 'q')) {
        // A lever's top-view lines can lose their contrast where the lever stands over A's bright
        // top face (out of focus below it): that lever is left out of eqs (7)-(14) this cycle.
        lines_missed[m.predicted.name] = m.failure;
      } else {
        missing += (missing.empty() ? "" : "; ") + m.failure;
      }
    }
  }
  log_.log(record_kind::kMeasurement, {{"what", what}, {"lines", lines}, {"not_found", lines_missed}}, truth_json());
  show_feature_lines(std::move(shown));
  if (!missing.empty()) throw Error("missing features (" + what + "): " + missing);
  return found;
}

void Align000Procedure::locate(const Images& images, const std::vector<PredictedLine>& predicted,
                               const std::string& part, std::map<std::string, Eigen::Vector2d>& shifts) {
  nlohmann::json found = nlohmann::json::object();
  for (const auto& [cam, image] : images.by_camera) {
    auto of_cam = lines_of_camera(predicted, cam);
    if (of_cam.empty() || shifts.count(cam)) continue;
    const Eigen::Vector2d camera_shift = shifts_.count(cam) ? shifts_.at(cam) : Eigen::Vector2d::Zero();
    of_cam = shift_predictions(of_cam, camera_shift);
    const PredictionShift shift = find_prediction_shift(image, of_cam, options_.shift_search);
    if (!shift.ok()) throw Error("missing features: could not locate " + part + " in " + cam + ": " + shift.failure);
    shifts[cam] = camera_shift + shift.shift_px;
    found[cam] = {{"shift_px", vec_json(shifts[cam])}, {"lines_agreeing", shift.lines_agreeing},
                  {"lines_searched", shift.lines_searched}, {"rms_px", shift.rms_px}};
  }
  log_.log(record_kind::kMeasurement,
           {{"what", part + " located in each camera (shift from the nominal prediction)"}, {"shifts", found}});
}

void Align000Procedure::move_axes(const std::vector<std::pair<std::string, double>>& targets, const std::string& why) {
  confirmed_move(bench_, log_, approved_targets(targets, why), why,
                 {options_.move_time_factor, options_.move_time_margin_s, options_.target_tolerance_steps}, max_speed_,
                 resolution_);
}

void Align000Procedure::snapshot(const Images& images, const Lines& lines, const std::string& moment) {
  if (!options_.keep_snapshots && !options_.save_snapshot_frames) return;
  const Scene scene = nominal_now();
  for (const auto& [cam, image] : images.by_camera) {
    if (options_.save_snapshot_frames) log_.save_frame(cam, image, truth_json());
    if (!options_.keep_snapshots) continue;
    cv::Mat bgr;
    if (image.channels() == 1) {
      cv::cvtColor(image, bgr, cv::COLOR_GRAY2BGR);
    } else {
      bgr = image.clone();
    }
    auto draw = [&](const tracking::ExtractedLine& l, const cv::Scalar& colour) {
      const Eigen::Vector2d d = (l.p2 - l.p1).normalized();
      const Eigen::Vector2d p = l.p1 - 150.0 * d, q = l.p2 + 150.0 * d;
      cv::line(bgr, cv::Point2d(p.x(), p.y()), cv::Point2d(q.x(), q.y()), colour, 5, cv::LINE_AA);
    };
    for (const auto& [name, l] : a_lines_) {
      const auto predicted = predict_a_lines(scene, options_.geometry);
      for (const auto& pl : predicted) {
        if (pl.name == name && pl.camera == cam) draw(l, cv::Scalar(255, 160, 0));  // A: blue
      }
    }
    for (const auto& [name, l] : lines) {
      const auto predicted = predict_b_lines(scene, options_.geometry);
      for (const auto& pl : predicted) {
        if (pl.name == name && pl.camera == cam) draw(l, cv::Scalar(0, 200, 255));  // B: amber
      }
    }
    if (options_.snapshot_width_px > 0 && bgr.cols > options_.snapshot_width_px) {
      const double f = static_cast<double>(options_.snapshot_width_px) / bgr.cols;
      cv::resize(bgr, bgr, cv::Size(), f, f, cv::INTER_AREA);
    }
    snapshots_.push_back({cam, moment, bgr});
  }
}

std::vector<int> Align000Procedure::complete_levers(const Lines& b, int at_least) const {
  std::vector<int> out;
  for (int r = 1; r <= options_.geometry.levers; ++r) {
    const std::string rs = std::to_string(r);
    if (b.count("L_b" + rs) && b.count("L_p" + rs) && b.count("L_q" + rs)) out.push_back(r);
  }
  if (static_cast<int>(out.size()) < at_least) {
    throw Error("missing features: only " + std::to_string(out.size()) + " of B's levers have all three lines in " +
                cam1_ + " (" + std::to_string(at_least) + " needed)");
  }
  return out;
}

std::vector<tracking::LeverLines> Align000Procedure::levers(const Lines& b, const std::vector<int>& which) const {
  std::vector<tracking::LeverLines> out;
  for (int r : which) {
    const std::string rs = std::to_string(r);
    out.push_back({line(b, "L_b" + rs), line(b, "L_p" + rs), line(b, "L_q" + rs)});
  }
  return out;
}

std::vector<Line2d> Align000Procedure::grooves(const std::vector<int>& which) const {
  std::vector<Line2d> out;
  for (int r : which) out.push_back(line(a_lines_, "L_a" + std::to_string(r)));
  return out;
}

// ---------------------------------------------------------------------------------------------
// The stages

void Align000Procedure::do_step() {
  try {
    switch (phase_) {
      case Phase::kMeasureB:
        check_calibration();
        if (is_finished(state())) return;
        measure_b();
        break;
      case Phase::kFocusShift: measure_focus_shift(); break;
      case Phase::kMoveOut: move_out(); break;
      case Phase::kRefocusA: refocus_a(); break;
      case Phase::kMeasureA: measure_a(); break;
      case Phase::kMoveBack: move_back(); break;
      case Phase::kServo: servo_cycle(); break;
      case Phase::kInsert: insert(); break;
      case Phase::kDone: break;
    }
  } catch (const std::exception& e) {
    fail(stage() + ": " + e.what());
  }
}

void Align000Procedure::check_calibration() {
  enter_stage("check calibration");
  const auto missing = calibration_.missing();
  if (!missing.empty()) {
    std::string list;
    for (const auto& m : missing) list += (list.empty() ? "" : ", ") + m;
    fail("refusing to start: the calibration set lacks " + list +
         " (paper 000's procedure needs the calibrated J1, J2, J3 and V2', V3': run the Jacobian calibration first)");
    return;
  }
  // The fixed J3 rows per camera and the view directions oriented as eqs (13)-(14) need them.
  const Eigen::Matrix<double, 2, 3> c2 = calibration_.j3->topRows<2>();
  const Eigen::Matrix<double, 2, 3> c3 = calibration_.j3->bottomRows<2>();
  calibration_.v2_prime = tracking::oriented_view_direction(*calibration_.v2_prime, *calibration_.j2, c2);
  calibration_.v3_prime = tracking::oriented_view_direction(*calibration_.v3_prime, *calibration_.j2, c3);
  log_.log(record_kind::kNote, {{"note", "calibration"},
                                {"J1_rad_per_rad", {vec_json(calibration_.j1->row(0).transpose()),
                                                    vec_json(calibration_.j1->row(1).transpose()),
                                                    vec_json(calibration_.j1->row(2).transpose())}},
                                {"V2_prime", vec_json(*calibration_.v2_prime)},
                                {"V3_prime", vec_json(*calibration_.v3_prime)}});
}

void Align000Procedure::measure_b() {
  enter_stage("measure B");
  const Images images = grab_all();
  auto predicted = predict_b_lines(nominal_now(), options_.geometry);
  locate(images, predicted, "B", shifts_);
  std::erase_if(predicted, [](const PredictedLine& l) { return l.name.find("_tip") != std::string::npos; });
  const Lines b = measure(images, predicted, "B before alignment", shifts_);
  snapshot(images, b, "before alignment");
  phase_ = options_.focus_probe_mm > 0 ? Phase::kFocusShift : Phase::kMoveOut;
}

void Align000Procedure::measure_focus_shift() {
  enter_stage("focus drive's image shift");
  const double f0 = bench_.motion().status(focus_axis_).target;
  std::vector<Lines> at;  // B's C1 lines with the drive at f0 - probe, f0 + probe
  for (const double offset : {-options_.focus_probe_mm, options_.focus_probe_mm}) {
    move_axes({{focus_axis_, f0 + offset}}, "probe the focus drive's image shift");
    auto predicted = lines_of_camera(predict_b_lines(nominal_now(), options_.geometry), cam1_);
    std::erase_if(predicted, [](const PredictedLine& l) { return l.name.find("_tip") != std::string::npos; });
    std::vector<Lines> frames;
    for (int k = 0; k < options_.focus_probe_frames; ++k) {
      frames.push_back(
          measure(grab({cam1_}), predicted, "B's C1 lines, focus drive " + std::to_string(offset) + " mm", shifts_));
    }
    at.push_back(median_of_lines(frames));
  }
  move_axes({{focus_axis_, f0}}, "focus C1 back on B's levers");
  // Each line moved by s (px): a s_x + b s_y = c_minus - c_plus; B's lever faces and sides run
  // in six directions, so the least squares is well posed.
  Eigen::MatrixXd m(0, 2);
  Eigen::VectorXd rhs(0);
  for (const auto& [name, minus] : at[0]) {
    const auto it = at[1].find(name);
    if (it == at[1].end()) continue;
    Line2d plus = it->second.line;
    if (plus.a * minus.line.a + plus.b * minus.line.b < 0) plus = Line2d{-plus.a, -plus.b, -plus.c};
    m.conservativeResize(m.rows() + 1, 2);
    rhs.conservativeResize(rhs.rows() + 1);
    m.row(m.rows() - 1) << minus.line.a, minus.line.b;
    rhs(rhs.rows() - 1) = minus.line.c - plus.c;
  }
  if (m.rows() < 3) throw Error("missing features: too few of B's C1 lines at both focus probes (" + std::to_string(m.rows()) + ")");
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(m, Eigen::ComputeThinU | Eigen::ComputeThinV);
  if (!(svd.singularValues()(1) > 0.2 * svd.singularValues()(0))) {
    throw Error("the focus probe's lines do not fix an image shift (they are nearly parallel)");
  }
  const Eigen::Vector2d shift = svd.solve(rhs);
  focus_shift_px_per_mm_ = shift / (2.0 * options_.focus_probe_mm);
  log_estimate("focus drive's image shift in C1 (px per mm of travel)", nlohmann::json::object(),
               {{"px_per_mm", vec_json(focus_shift_px_per_mm_)}, {"lines", m.rows()},
                {"rms_px", std::sqrt((m * shift - rhs).squaredNorm() / static_cast<double>(m.rows()))}});
  phase_ = Phase::kMoveOut;
}

void Align000Procedure::move_out() {
  enter_stage("move B out of view");
  out_from_ = {bench_.motion().status(manipulator_axes_[0]).target, bench_.motion().status(manipulator_axes_[1]).target};
  move_axes({{manipulator_axes_[0], out_from_.x() + options_.out_of_view_mm.x()},
             {manipulator_axes_[1], out_from_.y() + options_.out_of_view_mm.y()}},
            "move B out of the views");
  phase_ = Phase::kRefocusA;
}

void Align000Procedure::refocus_a() {
  enter_stage("refocus C1 on A");
  // Depths along C1's axis of B's lever top face (where C1 was focused) and of A's top face, at
  // B's position before it moved out; the focus drive moves C1 along its axis by the difference.
  std::map<std::string, double> t = travel();
  t[manipulator_axes_[0]] = out_from_.x() - initial_.at(manipulator_axes_[0]);
  t[manipulator_axes_[1]] = out_from_.y() - initial_.at(manipulator_axes_[1]);
  const Scene scene = nominal_scene_after(config_, t);
  const Camera& c1 = scene.camera(cam1_);
  const SceneModel& a = scene.model(options_.geometry.model_a);
  const SceneModel& b = scene.model(options_.geometry.model_b);
  const Datum* top = a.model->find_datum("top_centre");
  const Datum* p1 = b.model->find_datum("P1");
  if (top == nullptr || p1 == nullptr) throw Error("A's top_centre or B's P1 datum is missing");
  const double depth_a = (c1.cam_from_world * (a.world_from_model * top->point)).z();
  const double depth_b = (c1.cam_from_world * (b.world_from_model * p1->point)).z();
  focus_b_ = bench_.motion().status(focus_axis_).target;
  move_axes({{focus_axis_, focus_b_ + (depth_a - depth_b)}}, "refocus C1 from B's levers onto A's top face");
  phase_ = Phase::kMeasureA;
}

void Align000Procedure::measure_a() {
  enter_stage("measure A");
  const Images images = grab_all();
  const Scene scene = nominal_now();
  const auto predicted = predict_a_lines(scene, options_.geometry);
  locate(images, predicted, "A", a_shifts_);
  a_lines_ = measure(images, predicted, "A (B out of view)", a_shifts_);
  // C1 moved sideways with the refocus (measure_focus_shift): A's C1 lines and region are taken
  // back into the image C1 has when focused on B, where B's lines are measured.
  const Eigen::Vector2d refocus_shift =
      focus_shift_px_per_mm_ * (bench_.motion().status(focus_axis_).target - focus_b_);
  for (auto& [name, l] : a_lines_) {
    if (name.size() == 4 && name.rfind("L_a", 0) == 0) {  // L_a1..3, C1's
      l.line = tracking::shifted(l.line, -refocus_shift);
      l.p1 -= refocus_shift;
      l.p2 -= refocus_shift;
    }
  }
  PredictedCircle contour = predict_a_contour(scene, options_.geometry);
  if (const auto it = a_shifts_.find(cam1_); it != a_shifts_.end()) contour.centre += it->second;
  const cv::Mat& c1 = images.by_camera.at(cam1_);
  const double r = contour.radius_px * 1.15;
  const cv::Rect roi = cv::Rect(static_cast<int>(contour.centre.x() - r), static_cast<int>(contour.centre.y() - r),
                                static_cast<int>(2 * r), static_cast<int>(2 * r)) &
                       cv::Rect(0, 0, c1.cols, c1.rows);
  region_ = tracking::otsu_region(c1, roi);
  if (refocus_shift.norm() > 0.0) {
    const cv::Mat back = (cv::Mat_<double>(2, 3) << 1, 0, -refocus_shift.x(), 0, 1, -refocus_shift.y());
    cv::warpAffine(region_, region_, back, region_.size(), cv::INTER_NEAREST);
  }
  log_estimate("A's C1 lines and region moved back by the refocus shift (px)", nlohmann::json::object(),
               {{"shift_px", vec_json(-refocus_shift)}});
  log_.log(record_kind::kMeasurement, {{"what", "A's region R (Otsu)"}, {"pixels", cv::countNonZero(region_)},
                                       {"roi", {roi.x, roi.y, roi.width, roi.height}}});
  phase_ = Phase::kMoveBack;
}

void Align000Procedure::move_back() {
  enter_stage("move B back, refocus C1 on B");
  move_axes({{manipulator_axes_[0], out_from_.x()}, {manipulator_axes_[1], out_from_.y()}, {focus_axis_, focus_b_}},
            "bring B back over A and C1 back onto B's levers");
  for (int k = 0; k < 3; ++k) rotation_start_(k) = bench_.motion().status(platform_axes_[k]).target;
  orientation_pi_ = std::make_unique<PiController>(3, options_.orientation_gains, "coarse orientation PI");
  position_pi_ = std::make_unique<PiController>(2, options_.position_gains, "position PI");
  phase_ = Phase::kServo;
  servo_ = Servo::kCoarse;
}

void Align000Procedure::servo_cycle() {
  ++counts_.control_steps;
  auto predicted = predict_b_lines(nominal_now(), options_.geometry);
  std::erase_if(predicted, [](const PredictedLine& l) { return l.name.find("_tip") != std::string::npos; });
  Images images;
  std::vector<Lines> frames;
  for (int k = 0; k < options_.frames_per_cycle; ++k) {
    images = grab_all();
    frames.push_back(measure(images, predicted, "B", shifts_));
  }
  const Lines b = median_of_lines(frames);
  if (servo_ == Servo::kCoarse) {
    if (!coarse(b)) return;
    servo_ = Servo::kFine;
  }
  if (servo_ == Servo::kFine) {
    if (!fine(b)) return;
    servo_ = Servo::kFeatureLines;
  }
  if (servo_ == Servo::kFeatureLines) {
    feature_lines(b);
    snapshot(images, b, "after orientation");
    servo_ = Servo::kPosition;
  }
  if (servo_ == Servo::kPosition) {
    if (!position(b, images)) return;
    snapshot(images, b, "after position");
    phase_ = Phase::kInsert;
  }
}

bool Align000Procedure::coarse(const Lines& b) {
  enter_stage("coarse orientation");
  ++counts_.coarse;
  tracking::CoarseOrientationLines l;
  l.c1_median = options_.coarse_c1_median;
  const std::string i2 = cam2_.substr(1), i3 = cam3_.substr(1);
  for (int r = 1; r <= options_.geometry.levers; ++r) {
    if (!b.count("L_b" + std::to_string(r))) continue;
    l.c1_b.push_back(line(b, "L_b" + std::to_string(r)));
    l.c1_a.push_back(line(a_lines_, "L_a" + std::to_string(r)));
  }
  if (l.c1_b.empty()) throw Error("missing features: none of B's lever faces L_b1..3 was found in " + cam1_);
  for (const char* k : {"4", "5"}) {
    l.c2_b.push_back(line(b, "L_" + i2 + "b" + k));
    l.c2_a.push_back(line(a_lines_, "L_" + i2 + "a" + k));
    l.c3_b.push_back(line(b, "L_" + i3 + "b" + k));
    l.c3_a.push_back(line(a_lines_, "L_" + i3 + "a" + k));
  }
  const tracking::CoarseOrientation co = tracking::coarse_orientation(l, *calibration_.j1);
  last_rotation_ = co.rotation_rad;
  log_estimate("coarse orientation (eqs 7-8, inv(J1))",
               {{"dtheta_x_deg", rad_to_deg(co.rotation_rad.x())},
                {"dtheta_y_deg", rad_to_deg(co.rotation_rad.y())},
                {"dtheta_z_deg", rad_to_deg(co.rotation_rad.z())}},
               {{"image_error_deg", vec_json(co.image_error_rad * (180.0 / kPi))}});
  if (co.rotation_rad.cwiseAbs().maxCoeff() < options_.coarse_threshold_rad) return true;
  if (counts_.coarse >= options_.max_coarse_cycles) {
    throw Error("coarse orientation did not converge below " + std::to_string(rad_to_deg(options_.coarse_threshold_rad)) +
                " deg within " + std::to_string(options_.max_coarse_cycles) + " cycles");
  }
  const Eigen::VectorXd u = orientation_pi_->update(co.rotation_rad);
  std::vector<std::pair<std::string, double>> targets;
  for (int k = 0; k < 3; ++k) targets.push_back({platform_axes_[k], rotation_start_(k) + platform_sign_ * u(k)});
  move_axes(targets, "coarse orientation");
  return false;
}

bool Align000Procedure::fine(const Lines& b) {
  enter_stage("fine orientation");
  ++counts_.fine;
  fine_levers_ = complete_levers(b, 2);
  auto corners = tracking::lever_corners(levers(b, fine_levers_));
  if (options_.fine_corners_at_model_width) {
    const SceneModel& bm = nominal_now().model(options_.geometry.model_b);
    const Datum* p1 = bm.model->find_datum("P1");
    const Datum* q1 = bm.model->find_datum("Q1");
    if (p1 == nullptr || q1 == nullptr) throw Error("B has no P1, Q1 datums (its lever corners)");
    const double px_per_mm = std::abs(a_centre_and_groove_distance().z()) / groove_radius_mm();
    corners = tracking::corners_at_width(corners, (p1->point - q1->point).norm() * px_per_mm);
  }
  last_fine_ = tracking::fine_orientation(corners, grooves(fine_levers_), region_, options_.fine);
  nlohmann::json in_p = nlohmann::json::array(), in_q = nlohmann::json::array();
  for (bool v : last_fine_.p_in_region) in_p.push_back(v);
  for (bool v : last_fine_.q_in_region) in_q.push_back(v);
  log_estimate("fine orientation (eqs 9-12)", {{"dtheta_c1_deg", rad_to_deg(last_fine_.delta_theta_c1_rad)}},
               {{"translation_px", vec_json(last_fine_.translation)},
                {"distance_sum_px", last_fine_.distance_sum_px},
                {"levers", fine_levers_},
                {"p_in_region", in_p},
                {"q_in_region", in_q}});
  if (last_fine_.both_in_region) {
    throw Error("lever corners P and Q both fall in A's region R: the levers would touch the grooves whichever way B turns");
  }
  if (last_fine_.delta_theta_c1_rad == 0.0) return true;
  if (counts_.fine >= options_.max_fine_cycles) {
    throw Error("fine orientation did not clear the corners from R within " + std::to_string(options_.max_fine_cycles) + " cycles");
  }
  ++counts_.fine_rotations;
  // B turns about +Z_w by -fine_sign * dtheta (the platform carrying A turns it the other way).
  const double about_z = -options_.fine_sign * last_fine_.delta_theta_c1_rad * (platform_sign_ < 0 ? 1.0 : -1.0);
  const double target = bench_.motion().status(rz_axis_).target + rz_sign_ * about_z;
  move_axes({{rz_axis_, target}}, "fine orientation step");
  return false;
}

Eigen::Vector3d Align000Procedure::a_centre_and_groove_distance() const {
  const std::vector<Line2d> g = grooves({1, 2, 3});
  Eigen::MatrixXd m(static_cast<int>(g.size()), 3);
  Eigen::VectorXd rhs(static_cast<int>(g.size()));
  for (std::size_t r = 0; r < g.size(); ++r) {
    m.row(static_cast<int>(r)) << g[r].a, g[r].b, -1.0;
    rhs(static_cast<int>(r)) = -g[r].c;
  }
  return m.colPivHouseholderQr().solve(rhs);
}

double Align000Procedure::groove_radius_mm() const {
  const SceneModel& a = nominal_now().model(options_.geometry.model_a);
  const Datum* g1 = a.model->find_datum("groove_1");
  if (g1 == nullptr || g1->kind != Datum::Kind::kSegment) throw Error("A has no groove_1 segment datum");
  return (0.5 * (g1->point + g1->other)).head<2>().norm();
}

void Align000Procedure::feature_lines(const Lines& b) {
  enter_stage("A's feature lines");
  // A's axis in C1: the point at equal distance from the three groove lines (they are chords at
  // the same radius, oriented alike around the axis); the distance gives A's scale in C1's image,
  // and with it the outer radius (no nominal px/mm enters).
  const Eigen::Vector3d sol = a_centre_and_groove_distance();
  const Scene scene = nominal_now();
  const SceneModel& a = scene.model(options_.geometry.model_a);
  const double outer_radius_px = std::abs(sol.z()) * options_.geometry.a_outer_radius_mm / groove_radius_mm();

  // The rows where B's tip meets A's top face in the side cameras: eq (15) compares there.
  const Datum* top = a.model->find_datum("top_centre");
  if (top == nullptr) throw Error("A has no top_centre datum");
  v_ref_c2_ = scene.camera(cam2_).project(a.world_from_model * top->point).y();
  v_ref_c3_ = scene.camera(cam3_).project(a.world_from_model * top->point).y();

  const std::vector<int> which = complete_levers(b, 2);
  const std::vector<tracking::LeverCorners> groove_points =
      options_.coaxial_feature_lines ? std::vector<tracking::LeverCorners>{}
                                     : tracking::groove_points(levers(b, which), grooves(which), last_fine_.translation);
  // For the coaxial feature lines: both parts' silhouettes predicted with B put on A's axis at its
  // present height, its levers in A's grooves (the models' frames then coincide but for the
  // height). B's turn about the axis relative to camera i's view (on benches as made up to 0.2 deg,
  // from A's and the camera's mounting) is not measured: it moves the middle of B's silhouettes in
  // C3 by 0.7 px at 0.2 deg.
  std::vector<PredictedLine> coaxial_lines;
  Scene coaxial = scene;
  if (options_.coaxial_feature_lines) {
    SceneModel& bm = coaxial.model(options_.geometry.model_b);
    const double b_height = (a.world_from_model.inverse() * bm.world_from_model.translation()).z();
    bm.world_from_model = a.world_from_model * Eigen::Translation3d(0.0, 0.0, b_height);
    coaxial_lines = predict_b_lines(coaxial, options_.geometry);
    for (PredictedLine& l : predict_a_lines(coaxial, options_.geometry)) coaxial_lines.push_back(std::move(l));
  }
  // Where the side lines are, in the side cameras' images at v_ref: as the models put them, and
  // (with an expected image) as the extraction finds them in the image the camera's optics would
  // form of the coaxial scene. The two differ by what the defocus does to each silhouette: B's
  // left one in C2 is two lever corners 2.2 mm apart in depth, found 2-5 px outside it on benches
  // as made, where its right one (a lever face seen edge-on) and A's are found within 1 px.
  std::map<std::string, double> found_u;
  nlohmann::json optics = nlohmann::json::object();
  const std::map<std::string, double> v_refs = {{cam2_, v_ref_c2_}, {cam3_, v_ref_c3_}};
  if (options_.coaxial_feature_lines && expected_image_) {
    for (const auto& [cam, v_ref] : v_refs) {
      const std::string i = cam.substr(1);
      const std::vector<std::string> names = {"L_" + i + "a4", "L_" + i + "a5", "L_" + i + "b4", "L_" + i + "b5"};
      std::vector<PredictedLine> side;
      for (const PredictedLine& l : coaxial_lines) {
        if (std::find(names.begin(), names.end(), l.name) != names.end()) side.push_back(l);
      }
      const std::vector<MeasuredLine> found = measure_lines(expected_image_(coaxial, cam), side, options_.features);
      std::map<std::string, double> u;
      nlohmann::json shift = nlohmann::json::object();
      for (const MeasuredLine& m : found) {
        if (!m.found) continue;
        u[m.predicted.name] = tracking::line_u_at(m.found->line, v_ref);
        shift[m.predicted.name] = u[m.predicted.name] - tracking::line_u_at(m.predicted.line, v_ref);
      }
      if (u.size() == names.size()) {
        found_u.insert(u.begin(), u.end());
        optics[cam] = {{"found_minus_geometric_px", shift}};
      } else {
        optics[cam] = {{"not_used", "not every side line was found in the expected image"}, {"found", shift}};
      }
    }
  }
  auto predicted_u = [&](const std::string& name, double v) {
    if (auto it = found_u.find(name); it != found_u.end()) return it->second;
    for (const PredictedLine& l : coaxial_lines) {
      if (l.name == name) return tracking::line_u_at(l.line, v);
    }
    throw Error("coaxial feature lines: no prediction of " + name);
  };
  auto one = [&](const std::string& cam, const Eigen::Matrix<double, 2, 3>& rows, const Eigen::Vector2d& v,
                 double v_ref) {
    const std::string i = cam.substr(1);
    const Line2d& a_left = line(a_lines_, "L_" + i + "a4");
    const Line2d& a_right = line(a_lines_, "L_" + i + "a5");
    if (options_.coaxial_feature_lines) {
      tracking::CoaxialFeatureInput in;
      in.a_left = a_left;
      in.a_right = a_right;
      in.v_ref = v_ref;
      in.predicted_a_left_u = predicted_u("L_" + i + "a4", v_ref);
      in.predicted_a_right_u = predicted_u("L_" + i + "a5", v_ref);
      const double middle = 0.5 * (in.predicted_a_left_u + in.predicted_a_right_u);
      in.predicted_b_left_from_a_middle_px = predicted_u("L_" + i + "b4", v_ref) - middle;
      in.predicted_b_right_from_a_middle_px = predicted_u("L_" + i + "b5", v_ref) - middle;
      return tracking::coaxial_feature_lines(in);
    }
    tracking::FeatureLineInput in;
    in.groove_points = groove_points;
    in.a_centre_c1 = sol.head<2>();
    in.a_outer_radius_px = outer_radius_px;
    in.view_direction = v;
    in.j2 = *calibration_.j2;
    in.j3_rows = rows;
    in.a_left = a_left;
    in.a_right = a_right;
    return tracking::feature_lines(in);
  };
  lines_c2_ = one(cam2_, calibration_.j3->topRows<2>(), *calibration_.v2_prime, v_ref_c2_);
  lines_c3_ = one(cam3_, calibration_.j3->bottomRows<2>(), *calibration_.v3_prime, v_ref_c3_);
  log_estimate(options_.coaxial_feature_lines ? "A's feature lines (B's silhouettes on A's axis, from the models)"
                                               : "A's feature lines (eqs 13-14)",
               nlohmann::json::object(),
               {{"a_centre_c1_px", vec_json(sol.head<2>())},
                {"a_outer_radius_px", outer_radius_px},
                {"expected_images", optics},
                {"displacement_2s1_px", vec_json(lines_c2_.left_displacement_px)},
                {"displacement_2s2_px", vec_json(lines_c2_.right_displacement_px)},
                {"displacement_3s1_px", vec_json(lines_c3_.left_displacement_px)},
                {"displacement_3s2_px", vec_json(lines_c3_.right_displacement_px)}});
}

tracking::PositionError Align000Procedure::position_error_of(const Lines& b) const {
  const std::string i2 = cam2_.substr(1), i3 = cam3_.substr(1);
  const double du2 = tracking::position_error_u(line(b, "L_" + i2 + "b4"), line(b, "L_" + i2 + "b5"),
                                                lines_c2_.left, lines_c2_.right, v_ref_c2_);
  const double du3 = tracking::position_error_u(line(b, "L_" + i3 + "b4"), line(b, "L_" + i3 + "b5"),
                                                lines_c3_.left, lines_c3_.right, v_ref_c3_);
  return tracking::position_error(du2, du3, *calibration_.j3);
}

bool Align000Procedure::position(const Lines& b, const Images&) {
  enter_stage("position");
  ++counts_.position;
  const tracking::PositionError pe = position_error_of(b);
  const double du2 = pe.image_error_px(0), du3 = pe.image_error_px(2);
  last_translation_ = pe.translation_mm.head<2>();
  log_estimate("position (eq 15, pinv(J3))",
               {{"dx_um", 1000.0 * pe.translation_mm.x()}, {"dy_um", 1000.0 * pe.translation_mm.y()}},
               {{"du_c2_px", du2}, {"du_c3_px", du3}, {"dz_um", 1000.0 * pe.translation_mm.z()}});
  if (last_translation_.cwiseAbs().maxCoeff() < options_.position_threshold_mm) {
    final_truth_ = truth_now();
    return true;
  }
  if (counts_.position >= options_.max_position_cycles) {
    throw Error("position alignment did not converge below " + std::to_string(1000 * options_.position_threshold_mm) +
                " um within " + std::to_string(options_.max_position_cycles) + " cycles");
  }
  if (position_pi_->updates() == 0) {
    translation_start_ = {bench_.motion().status(manipulator_axes_[0]).target,
                          bench_.motion().status(manipulator_axes_[1]).target};
  }
  const Eigen::VectorXd u = position_pi_->update(last_translation_);
  move_axes({{manipulator_axes_[0], translation_start_.x() + manipulator_sign_ * u(0)},
             {manipulator_axes_[1], translation_start_.y() + manipulator_sign_ * u(1)}},
            "position alignment");
  return false;
}

void Align000Procedure::start_insertion() {
  const Scene scene = nominal_now();
  const SceneModel& a = scene.model(options_.geometry.model_a);
  const SceneModel& b = scene.model(options_.geometry.model_b);
  const Datum* top = a.model->find_datum("top_centre");
  const Datum* tip = b.model->find_datum("tip");
  if (top == nullptr || tip == nullptr) throw Error("A's top_centre or B's tip datum is missing");
  Insertion s;
  s.gap_mm = (b.world_from_model * tip->point).z() - (a.world_from_model * top->point).z();
  s.depth_mm = s.gap_mm + options_.insertion_fraction * options_.b_length_mm;
  const std::string& z_axis = manipulator_axes_[2];
  double z_sign = 1.0;
  for (const auto& st : config_.stages) {
    for (const auto& ax : st.axes) {
      if (ax.drive.name == z_axis) z_sign = ax.direction.z() >= 0 ? 1.0 : -1.0;
    }
  }
  // Along A's axis as the side cameras see it, not along the manipulator's Z: A stands as its
  // fixture holds it, and a tilt of 0.1 deg alone would take B 5 um sideways over 3 mm, half
  // the 10 um clearance. In camera i the image motion J3_i m of a manipulator motion m must run
  // along A's silhouettes (direction d_i): d_i x (J3_i m) = 0, one row per camera; m is the null
  // vector of the two rows. Its error (A's silhouettes are short: about 0.05 deg) is what the
  // lateral corrections on the way down take out.
  auto axis_direction = [&](const std::string& cam) {
    const std::string i = cam.size() > 1 ? cam.substr(1) : cam;
    Eigen::Vector2d d1 = line(a_lines_, "L_" + i + "a4").direction(), d2 = line(a_lines_, "L_" + i + "a5").direction();
    if (d1.dot(d2) < 0) d2 = -d2;
    return Eigen::Vector2d((d1 + d2).normalized());
  };
  auto row = [&](const Eigen::Vector2d& d, const Eigen::Matrix<double, 2, 3>& j) {
    return Eigen::Vector3d(d.x() * j.row(1).transpose() - d.y() * j.row(0).transpose());
  };
  const Eigen::Vector3d r2 = row(axis_direction(cam2_), calibration_.j3->topRows<2>());
  const Eigen::Vector3d r3 = row(axis_direction(cam3_), calibration_.j3->bottomRows<2>());
  Eigen::Vector3d m = r2.cross(r3);
  if (!(std::abs(m.z()) > 1e-12)) throw Error("A's axis seen from the side cameras gives no insertion direction");
  m /= -z_sign * m.z();  // unit travel down the manipulator's Z
  const double tilt_deg = rad_to_deg(std::atan(m.head<2>().norm()));
  if (tilt_deg > options_.max_insertion_tilt_deg) {
    throw Error("A's axis appears tilted by " + std::to_string(tilt_deg) + " deg from the manipulator's Z (more than " +
                std::to_string(options_.max_insertion_tilt_deg) + "): refusing to insert");
  }
  s.direction = m;
  s.max_cycles = static_cast<int>(std::ceil(s.depth_mm / options_.insertion_step_mm)) + options_.insertion_extra_cycles;
  log_.log(record_kind::kEstimate, {{"what", "insertion direction (manipulator X, Y, Z per mm down)"},
                                    {"direction", vec_json(m)}, {"tilt_deg", tilt_deg}, {"depth_mm", s.depth_mm},
                                    {"gap_mm", s.gap_mm}},
           truth_json());
  insertion_ = s;
}

Eigen::Vector2d Align000Procedure::insertion_lateral_error() {
  const Insertion& s = *insertion_;
  // B's side lines on what of the levers still stands above A's top face (the rest is in A).
  Paper000Geometry g = options_.geometry;
  const double inside = s.done_mm - s.gap_mm;  // B's tip below A's top
  g.b_side_from_z_mm = std::max(g.b_side_from_z_mm, inside + options_.insertion_visible_margin_mm);
  if (g.b_side_to_z_mm < g.b_side_from_z_mm + options_.insertion_min_visible_mm) {
    g.b_side_to_z_mm = std::min(g.lever_top_z_mm - options_.insertion_visible_margin_mm,
                                g.b_side_from_z_mm + options_.insertion_min_visible_mm);
  }
  if (!(g.b_side_to_z_mm > g.b_side_from_z_mm + 0.2)) {
    throw Error("too little of B's levers stands above A's top to measure B's position (" +
                std::to_string(g.b_side_to_z_mm - g.b_side_from_z_mm) + " mm)");
  }
  auto predicted = predict_b_lines(nominal_now(), g);
  std::erase_if(predicted, [](const PredictedLine& l) { return l.name.find("_tip") != std::string::npos; });
  std::vector<Lines> frames;
  for (int k = 0; k < options_.insertion_frames; ++k) {
    frames.push_back(measure(grab({cam2_, cam3_}), predicted, "B's levers above A during the insertion", shifts_));
  }
  const tracking::PositionError pe = position_error_of(median_of_lines(frames));
  log_estimate("insertion: position (eq 15 on the levers above A)",
               {{"dx_um", 1000.0 * pe.translation_mm.x()}, {"dy_um", 1000.0 * pe.translation_mm.y()}},
               {{"du_c2_px", pe.image_error_px(0)}, {"du_c3_px", pe.image_error_px(2)}, {"travel_mm", s.done_mm},
                {"b_tip_in_a_mm", inside}});
  return pe.translation_mm.head<2>();
}

void Align000Procedure::insert() {
  enter_stage("insert");
  if (!insertion_) start_insertion();
  Insertion& s = *insertion_;
  ++counts_.insertion;
  if (counts_.insertion > s.max_cycles) {
    throw Error("the insertion did not end within " + std::to_string(s.max_cycles) + " cycles");
  }
  // Closed loop: before each step down, B's lateral error as the side cameras see it now is
  // taken out (when beyond the tolerance: the manipulator moves in 1 um steps with 2 um of
  // backlash, so chasing less would chase the noise). At the depth it is measured and logged
  // only: the levers are in the grooves, and the little of them still above A measures worst.
  const Eigen::Vector2d e = insertion_lateral_error();
  const bool at_depth = s.done_mm >= s.depth_mm - 1e-9;
  const bool correct = !at_depth && e.cwiseAbs().maxCoeff() > options_.insertion_tolerance_mm;
  if (at_depth) {
    const auto truth = truth_json();
    log_.log(record_kind::kMeasurement, {{"what", "insertion done"}, {"depth_mm", s.done_mm}}, truth);
    phase_ = Phase::kDone;
    succeed();
    return;
  }
  const double step = std::min(options_.insertion_step_mm, s.depth_mm - s.done_mm);
  std::vector<std::pair<std::string, double>> targets;
  for (int k = 0; k < 3; ++k) {
    double t = bench_.motion().status(manipulator_axes_[k]).target + step * s.direction(k);
    if (correct && k < 2) t += manipulator_sign_ * e(k);
    targets.push_back({manipulator_axes_[k], t});
  }
  move_axes(targets, "insert: " + std::to_string(s.done_mm + step) + " of " + std::to_string(s.depth_mm) + " mm" +
                         (correct ? ", with a lateral correction" : ""));
  s.done_mm += step;
}

void Align000Procedure::on_stop() {
  hw::MotionLayer& motion = bench_.motion();
  std::string failures;
  for (const std::string& axis : motion.axis_names()) {
    try {
      motion.stop(axis);
    } catch (const std::exception& e) {
      failures += (failures.empty() ? "" : "; ") + std::string(e.what());
    }
  }
  log_.log(record_kind::kCommand, {{"command", "stop all axes"}, {"why", "safe state: " + reason()},
                                   {"failures", failures}},
           truth_json());
  if (!failures.empty()) throw Error("stopping the axes: " + failures);
}

}  // namespace loupe::assembly
