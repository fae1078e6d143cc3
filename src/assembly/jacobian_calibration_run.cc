#include "assembly/jacobian_calibration_run.h"
#include "assembly/silhouette_pair.h"

#include <Eigen/SVD>
#include <cmath>
#include <limits>

#include "calib/optical_axes.h"
#include "core/error.h"
#include "core/log.h"
#include "tracking/feature_lines_000.h"

namespace loupe::assembly {
namespace {

std::optional<Eigen::Vector2d> corner(const std::map<std::string, Line2d>& lines, const std::string& side,
                                      const std::string& base) {
  const auto a = lines.find(side), b = lines.find(base);
  if (a == lines.end() || b == lines.end()) return std::nullopt;
  return intersection(a->second, b->second, 1e-3);
}

// Mean displacement of the points named by (side, base) line pairs found in both measurements.
Eigen::Vector2d mean_point_change(const std::map<std::string, Line2d>& before, const std::map<std::string, Line2d>& after,
                                  const std::vector<std::pair<std::string, std::string>>& pairs, const std::string& what) {
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  int n = 0;
  for (const auto& [side, base] : pairs) {
    const auto p0 = corner(before, side, base), p1 = corner(after, side, base);
    if (!p0 || !p1) continue;
    sum += *p1 - *p0;
    ++n;
  }
  if (n == 0) throw Error(what + ": no feature point was measured in both frames");
  return sum / n;
}

}  // namespace

double mean_angle_change(const std::map<std::string, Line2d>& before, const std::map<std::string, Line2d>& after,
                         const std::vector<std::string>& names, const std::string& what) {
  double sum = 0.0;
  int n = 0;
  for (const std::string& name : names) {
    const auto a = before.find(name), b = after.find(name);
    if (a == before.end() || b == after.end()) continue;
    sum += calib::wrap_line_angle(b->second.angle() - a->second.angle());
    ++n;
  }
  if (n == 0) throw Error(what + ": no line was measured in both frames");
  return sum / n;
}

void JacobianCalibrationOptions::check() const {
  if (!(rotation_step_rad > 0.0)) throw Error("jacobian calibration: rotation step must be > 0");
  if (!(translation_step_mm > 0.0)) throw Error("jacobian calibration: translation step must be > 0");
  if (moves_per_direction < 2) throw Error("jacobian calibration: moves per direction must be >= 2");
  if (!(poll_s > 0.0) || !(move_timeout_s > poll_s)) throw Error("jacobian calibration: bad poll or timeout");
  if (!(take_up_rad >= 0.0) || !(take_up_mm >= 0.0)) throw Error("jacobian calibration: take-up must be >= 0");
  if (geometry.side_cameras.size() != 2) throw Error("jacobian calibration: needs exactly two side cameras");
  estimator.check();
  shift_search.check();
}

JacobianCalibrationRun::JacobianCalibrationRun(hw::Bench& bench, const hw::BenchConfig& config,
                                               JacobianCalibrationOptions options)
    : bench_(bench), config_(config), options_(std::move(options)) {
  options_.check();
  rot_axes_ = bench_.stage(hw::StageRole::kRotationPlatform).axes;
  trans_axes_ = bench_.stage(hw::StageRole::kManipulator).axes;
  if (rot_axes_.size() != 3) throw Error("jacobian calibration: the rotation platform needs 3 axes (X, Y, Z)");
  if (trans_axes_.size() != 3) throw Error("jacobian calibration: the manipulator needs 3 axes (X, Y, Z)");
  for (const auto& a : rot_axes_) {
    if (bench_.motion().kind(a) != hw::AxisKind::kRotation) throw Error("jacobian calibration: platform axis '" + a + "' is not a rotation");
  }
  for (const auto& a : trans_axes_) {
    if (bench_.motion().kind(a) != hw::AxisKind::kTranslation) throw Error("jacobian calibration: manipulator axis '" + a + "' is not a translation");
  }
  bench_.camera(options_.geometry.top_camera);
  for (const auto& c : options_.geometry.side_cameras) bench_.camera(c);
  result_.rotation_axes = rot_axes_;
  result_.translation_axes = trans_axes_;
  build_plan();
}

void JacobianCalibrationRun::build_plan() {
  const int k = options_.moves_per_direction;
  auto group = [&](const std::vector<std::string>& axes, double step, Purpose purpose) {
    for (int i = 0; i < 3; ++i) {
      for (int dir : {+1, -1}) {
        for (int j = 0; j < k; ++j) {
          Move m{axes[i], i, dir * step, purpose, j == 0, true, dir == +1 && j == 0};
          plan_.push_back(m);
        }
      }
    }
  };
  group(rot_axes_, options_.rotation_step_rad, Purpose::kRotationSample);
  group(trans_axes_, options_.translation_step_mm, Purpose::kTranslationSample);
  if (options_.validate) {
    auto check = [&](const std::string& axis, double take_up, double amount, Purpose purpose) {
      if (take_up > 0.0) {
        plan_.push_back({axis, 0, -take_up, Purpose::kTakeUp, false, false, false});
        plan_.push_back({axis, 0, +take_up, Purpose::kTakeUp, false, true, false});
      }
      plan_.push_back({axis, 0, amount, purpose, false, true, false});
      plan_.push_back({axis, 0, -amount, Purpose::kTakeUp, false, false, false});
    };
    check(rot_axes_[0], options_.take_up_rad, options_.validation_rotation_rad, Purpose::kRotationCheck);
    check(trans_axes_[0], options_.take_up_mm, options_.validation_translation_mm, Purpose::kTranslationCheck);
  }
}

int JacobianCalibrationRun::total_measurements() const {
  int n = 1;
  for (const Move& m : plan_) n += m.measure_after ? 1 : 0;
  return n;
}

JacobianCalibrationRun::Measurement JacobianCalibrationRun::measure() {
  const Scene scene = nominal_scene_after(config_, travel_);
  const std::vector<PredictedLine> predicted = predict_b_lines(scene, options_.geometry);
  std::vector<std::string> cameras = {options_.geometry.top_camera};
  cameras.insert(cameras.end(), options_.geometry.side_cameras.begin(), options_.geometry.side_cameras.end());
  Measurement out;
  for (const std::string& cam : cameras) {
    const hw::Frame frame = bench_.camera(cam).grab();
    if (frame.image.empty()) throw Error("camera '" + cam + "' delivered an empty frame");
    observe_frame(cam, frame.image);
    ++result_.frames;
    const std::vector<PredictedLine> of_cam = lines_of_camera(predicted, cam);
    if (!result_.shifts.count(cam)) {
      const PredictionShift shift = find_prediction_shift(frame.image, of_cam, options_.shift_search);
      if (!shift.ok()) throw Error("could not locate B in " + cam + ": " + shift.failure);
      LOUPE_LOG(kInfo, "jacobian calibration: B lies (" << shift.shift_px.x() << ", " << shift.shift_px.y()
                                                        << ") px from its nominal place in " << cam << " ("
                                                        << shift.lines_agreeing << " of " << shift.lines_searched
                                                        << " lines agree)");
      result_.shifts[cam] = shift;
    }
    const auto shifted = shift_predictions(of_cam, result_.shifts.at(cam).shift_px);
    std::vector<MeasuredLine> measured = measure_lines(frame.image, shifted, options_.features);
    fit_silhouette_pairs(measured, options_.geometry.side_cameras);  // B's side lines turn together
    for (const MeasuredLine& m : measured) {
      if (m.found) {
        out.lines[m.predicted.name] = m.found->line;
      } else {
        result_.lines_not_found.push_back(m.failure + " (measurement " + std::to_string(measurements_) + ")");
        out.not_found.push_back(m.failure);
      }
    }
  }
  ++measurements_;
  return out;
}

Eigen::Vector3d JacobianCalibrationRun::rotation_features(const Lines& b, const Lines& a) const {
  const std::string s2 = options_.geometry.side_cameras[0].substr(1), s3 = options_.geometry.side_cameras[1].substr(1);
  Eigen::Vector3d y;
  std::vector<std::string> c1;
  for (int r = 1; r <= options_.geometry.levers; ++r) {
    for (const char* l : {"L_b", "L_p", "L_q"}) c1.push_back(l + std::to_string(r));
  }
  y(0) = mean_angle_change(b, a, c1, "J1, C1 lines");
  y(1) = mean_angle_change(b, a, {"L_" + s2 + "b4", "L_" + s2 + "b5"}, "J1, side lines of camera " + s2);
  y(2) = mean_angle_change(b, a, {"L_" + s3 + "b4", "L_" + s3 + "b5"}, "J1, side lines of camera " + s3);
  return y;
}

Eigen::Matrix<double, 6, 1> JacobianCalibrationRun::translation_features(const Lines& b, const Lines& a) const {
  const std::string s2 = options_.geometry.side_cameras[0].substr(1), s3 = options_.geometry.side_cameras[1].substr(1);
  Eigen::Matrix<double, 6, 1> y;
  std::vector<std::pair<std::string, std::string>> c1;
  for (int r = 1; r <= options_.geometry.levers; ++r) {
    c1.push_back({"L_p" + std::to_string(r), "L_b" + std::to_string(r)});
    c1.push_back({"L_q" + std::to_string(r), "L_b" + std::to_string(r)});
  }
  y.head<2>() = mean_point_change(b, a, c1, "J2, lever corners in C1");
  for (int c = 0; c < 2; ++c) {
    const std::string i = c == 0 ? s2 : s3;
    y.segment<2>(2 + 2 * c) = mean_point_change(
        b, a, {{"L_" + i + "b4", "L_" + i + "b_tip"}, {"L_" + i + "b5", "L_" + i + "b_tip"}},
        "J3, B's tip corners in camera " + i);
  }
  return y;
}

void JacobianCalibrationRun::record(const Move& move, const Measurement& before, const Measurement& after) {
  const auto& b = before.lines;
  const auto& a = after.lines;
  // A feature missing from either frame: say which searches failed, and why.
  auto with_misses = [&](auto features) {
    try {
      return features();
    } catch (const Error& e) {
      std::string misses;
      for (const auto* m : {&before, &after}) {
        for (const std::string& f : m->not_found) misses += (misses.empty() ? "" : "; ") + f;
      }
      throw Error(std::string(e.what()) + " (moving " + move.axis + " by " + std::to_string(move.delta) +
                  (misses.empty() ? "" : "; not found: " + misses) + ")");
    }
  };
  auto angles = [&]() { return with_misses([&] { return rotation_features(b, a); }); };
  auto points = [&]() { return with_misses([&] { return translation_features(b, a); }); };
  calib::JacobianSample s;
  s.increment = Eigen::Vector3d::Zero();
  s.increment(move.index) = move.delta;
  s.after_reversal = move.after_reversal;
  switch (move.purpose) {
    case Purpose::kRotationSample:
      s.feature_change = angles();
      result_.rotation_samples.push_back(s);
      break;
    case Purpose::kTranslationSample:
      s.feature_change = points();
      result_.translation_samples.push_back(s);
      break;
    case Purpose::kRotationCheck:
      result_.rotation_check = JacobianValidation{move.delta, angles(), Eigen::Vector3d::Zero()};
      break;
    case Purpose::kTranslationCheck: {
      const Eigen::Matrix<double, 6, 1> y = points();
      result_.translation_check = JacobianValidation{move.delta, Eigen::VectorXd(y.tail<4>()), Eigen::Vector3d::Zero()};
      break;
    }
    case Purpose::kTakeUp:
      break;
  }
}

void JacobianCalibrationRun::finish_estimates() {
  JacobianCalibrationResult& r = result_;
  r.j1_fit = calib::estimate_image_jacobian(r.rotation_samples, options_.estimator, "J1");
  r.j1 = r.j1_fit.jacobian;
  std::vector<calib::JacobianSample> s2, s3;
  for (const auto& s : r.translation_samples) {
    s2.push_back({s.increment, s.feature_change.head(2), s.after_reversal});
    s3.push_back({s.increment, s.feature_change.tail(4), s.after_reversal});
  }
  r.j2_fit = calib::estimate_image_jacobian(s2, options_.estimator, "J2");
  r.j3_fit = calib::estimate_image_jacobian(s3, options_.estimator, "J3");
  r.j2 = r.j2_fit.jacobian;
  r.j3 = r.j3_fit.jacobian;

  // Backlash: on the reversal samples (not the first move of an axis, whose history is unknown),
  // the travel the images show against the travel commanded.
  auto lost = [&](const std::vector<calib::JacobianSample>& samples, const Eigen::MatrixXd& j, Purpose purpose) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero(), count = Eigen::Vector3d::Zero();
    std::size_t idx = 0;
    for (const Move& m : plan_) {
      if (m.purpose != purpose) continue;
      const calib::JacobianSample& s = samples.at(idx++);
      if (!m.after_reversal || m.first_of_axis) continue;
      const Eigen::VectorXd seen = calib::solve_increment(j, s.feature_change, "backlash");
      sum(m.index) += std::abs(m.delta) - std::abs(seen(m.index));
      count(m.index) += 1;
    }
    return Eigen::Vector3d(sum.cwiseQuotient(count.cwiseMax(1.0)));
  };
  r.backlash_rotation_rad = lost(r.rotation_samples, r.j1, Purpose::kRotationSample);
  r.backlash_translation_mm = lost(s3, r.j3, Purpose::kTranslationSample);

  try {
    const Eigen::Matrix<double, 2, 3> c2 = r.j3.topRows<2>(), c3 = r.j3.bottomRows<2>();
    r.v2 = calib::optical_axis(c2);
    r.v3 = calib::optical_axis(c3);
    r.v2_prime = tracking::oriented_view_direction(calib::view_direction(r.j2, *r.v2), r.j2, c2);
    r.v3_prime = tracking::oriented_view_direction(calib::view_direction(r.j2, *r.v3), r.j2, c3);
  } catch (const Error& e) {
    r.optical_axis_note = e.what();
    r.v2.reset(), r.v3.reset(), r.v2_prime.reset(), r.v3_prime.reset();
  }
  if (r.rotation_check) {
    r.rotation_check->recovered = calib::solve_increment(r.j1, r.rotation_check->feature_change, "J1");
  }
  if (r.translation_check) {
    r.translation_check->recovered = calib::solve_increment(r.j3, r.translation_check->feature_change, "J3");
  }
  // The sign check: each axis's fitted column against the one the bench file's nominal geometry
  // predicts (the predicted feature lines after a nominal move of that axis alone).
  auto lines_at = [&](const std::map<std::string, double>& travel) {
    Lines out;
    for (const PredictedLine& l : predict_b_lines(nominal_scene_after(config_, travel), options_.geometry)) out[l.name] = l.line;
    return out;
  };
  const Lines rest = lines_at({});
  r.sign_checks.clear();
  for (int k = 0; k < 3; ++k) {
    for (const bool rotation : {true, false}) {
      const std::string& axis = rotation ? rot_axes_[static_cast<std::size_t>(k)] : trans_axes_[static_cast<std::size_t>(k)];
      const double step = rotation ? options_.rotation_step_rad : options_.translation_step_mm;
      AxisSignCheck c;
      c.axis = axis;
      c.rotation = rotation;
      try {
        const Lines moved = lines_at({{axis, step}});
        const Eigen::VectorXd nominal =
            rotation ? Eigen::VectorXd(rotation_features(rest, moved) / step) : Eigen::VectorXd(translation_features(rest, moved) / step);
        const Eigen::VectorXd fitted = rotation ? Eigen::VectorXd(r.j1.col(k))
                                                : Eigen::VectorXd((Eigen::VectorXd(6) << r.j2.col(k), r.j3.col(k)).finished());
        const double norms = nominal.norm() * fitted.norm();
        c.cosine = norms > 0 ? nominal.dot(fitted) / norms : 0.0;
        c.agrees = c.cosine > 0.0;
      } catch (const Error& e) {
        c.note = e.what();
      }
      r.sign_checks.push_back(c);
    }
  }
  r.moves = static_cast<int>(plan_.size());
}

void JacobianCalibrationRun::do_step() {
  if (!have_reference_) {
    enter_stage("J1: rotation platform moves");
    previous_ = measure();
    have_reference_ = true;
    return;
  }
  if (next_ >= plan_.size()) {
    enter_stage("estimating");
    finish_estimates();
    succeed();
    return;
  }
  const Move& m = plan_[next_];
  if (!moving_) {
    if (m.purpose == Purpose::kTranslationSample) enter_stage("J2, J3: manipulator moves");
    if (m.purpose == Purpose::kRotationCheck || m.purpose == Purpose::kTranslationCheck) enter_stage("validation (V.B)");
    bench_.motion().move_by(m.axis, m.delta);
    travel_[m.axis] += m.delta;
    moving_ = true;
    waited_s_ = 0.0;
    return;
  }
  bench_.wait(options_.poll_s);
  waited_s_ += options_.poll_s;
  bench_.motion().poll();
  if (const auto fault = bench_.motion().fault()) {
    fail("motion fault while moving " + m.axis + ": " + *fault);
    return;
  }
  if (bench_.motion().any_moving()) {
    if (waited_s_ > options_.move_timeout_s) fail("axis " + m.axis + " still moving after " + std::to_string(waited_s_) + " s");
    return;
  }
  moving_ = false;
  if (m.measure_after) {
    const Measurement now = measure();
    record(m, previous_, now);
    previous_ = now;
  }
  ++next_;
}

void JacobianCalibrationRun::on_stop() {
  for (const auto& axes : {rot_axes_, trans_axes_}) {
    for (const auto& a : axes) {
      try {
        bench_.motion().stop(a);
      } catch (const std::exception& e) {
        LOUPE_LOG(kWarn, "jacobian calibration: stopping " << a << ": " << e.what());
      }
    }
  }
}

const JacobianCalibrationResult& JacobianCalibrationRun::result() const {
  if (state() != ProcedureState::kSucceeded) {
    throw Error("jacobian calibration: no result (" + std::string(to_string(state())) +
                (reason().empty() ? "" : ": " + reason()) + ")");
  }
  return result_;
}

calib::ImageJacobiansEntry jacobians_entry(const JacobianCalibrationResult& r) {
  calib::ImageJacobiansEntry j;
  j.J1 = r.j1;
  j.J1_rms_residual_rad = r.j1_fit.rms_residual;
  j.J1_samples = r.j1_fit.samples_fitted;
  j.J2 = r.j2;
  j.J2_rms_residual_px = r.j2_fit.rms_residual;
  j.J2_samples = r.j2_fit.samples_fitted;
  j.J3 = r.j3;
  j.J3_rms_residual_px = r.j3_fit.rms_residual;
  j.J3_samples = r.j3_fit.samples_fitted;
  if (r.v2) j.V2 = *r.v2;
  if (r.v3) j.V3 = *r.v3;
  if (r.v2_prime) j.V2_prime = *r.v2_prime;
  if (r.v3_prime) j.V3_prime = *r.v3_prime;
  return j;
}

JacobianConditioning jacobian_conditioning(const JacobianCalibrationResult& r) {
  auto condition = [](const Eigen::MatrixXd& m) {
    const Eigen::VectorXd s = Eigen::JacobiSVD<Eigen::MatrixXd>(m).singularValues();
    return s.size() == 0 || s(s.size() - 1) <= 0 ? std::numeric_limits<double>::infinity() : s(0) / s(s.size() - 1);
  };
  return {condition(r.j1), condition(r.j3)};
}

}  // namespace loupe::assembly
