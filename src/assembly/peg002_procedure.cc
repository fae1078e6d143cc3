#include "assembly/peg002_procedure.h"

#include "assembly/coaxial_offset.h"
#include "assembly/confirmed_move.h"
#include "assembly/virtual_calibration_pairs.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "calib/pose_from_lines.h"
#include "core/error.h"
#include "core/units.h"
#include "hw/simulated_bench.h"
#include "tracking/bright_rod_axis.h"
#include "tracking/bright_rod_end.h"
#include "tracking/line_extractor.h"
#include "tracking/profile_edge_search.h"
#include "tracking/ray_caster.h"

namespace loupe::assembly {
namespace {

nlohmann::json vec_json(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
nlohmann::json um_json(const Eigen::Vector3d& v) { return {{"x_um", 1000 * v.x()}, {"y_um", 1000 * v.y()}, {"z_um", 1000 * v.z()}}; }

bool contains(const std::vector<std::string>& list, const std::string& name) {
  return std::find(list.begin(), list.end(), name) != list.end();
}

Eigen::Vector3d datum_point(const SceneModel& m, const std::string& datum) {
  return m.world_from_model * m.model->datum(datum).point;  // Model::datum throws naming it
}

// Bilinear grey value (0 outside the image).
double grey_at(const cv::Mat& grey, const Eigen::Vector2d& p) {
  const int x = static_cast<int>(std::floor(p.x())), y = static_cast<int>(std::floor(p.y()));
  if (x < 0 || y < 0 || x + 1 >= grey.cols || y + 1 >= grey.rows) return 0.0;
  const double fx = p.x() - x, fy = p.y() - y;
  auto g = [&](int xx, int yy) { return static_cast<double>(grey.at<std::uint8_t>(yy, xx)); };
  return (1 - fy) * ((1 - fx) * g(x, y) + fx * g(x + 1, y)) + fy * ((1 - fx) * g(x, y + 1) + fx * g(x + 1, y + 1));
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Calibration, options, truth

std::vector<std::string> Peg002Calibration::missing() const {
  if (board_views.empty() && !intrinsics) return {"CCD-3 intrinsics (board views or calibrated intrinsics)"};
  return {};
}

tracking::SceneRegistrationOptions Peg002Options::default_registration() {
  tracking::SceneRegistrationOptions o;
  // Paper 002, eq (15): the rod moves along Z_w and the camera along X_w; the rod's distance
  // along the view (Y_w) comes from its mounting, which a monocular view measures poorly.
  o.servo.dof = {true, false, true, false, false, false};
  // Occlusion by the facing test alone: nothing stands between CCD-3 and the rod's end (the block
  // is behind it, the gripper below it in the image). Ray-cast occlusion registers the same on 40
  // benches (docs/procedure-peg002.md), at one BVH build per registration; it helps with several
  // cameras (register_scene_model_in_views).
  o.occlusion = tracking::Occlusion::kNone;
  o.servo.max_iterations = 30;
  return o;
}

tracking::MarkerPointsOptions Peg002Options::default_marker_points() {
  tracking::MarkerPointsOptions o;
  // The detector finds the corners from the plate's sides even where a jaw hides a corner.
  o.require_visible = false;
  // A corner's ray may pass beside the plate's nominal outline by the gripper's mounting error and
  // the calibration's (~0.1 mm measured): the point on the plate's plane is taken then.
  o.edge_tolerance_mm = 0.25;
  return o;
}

void Peg002Options::check() const {
  if (ccd1.empty() || ccd2.empty() || ccd3.empty()) throw Error("peg002: camera names must not be empty");
  if (!(jaw_open_mm > jaw_grip_mm) || !(jaw_grip_mm >= 0)) throw Error("peg002: jaw_open_mm must exceed jaw_grip_mm >= 0");
  if (!(min_peg_contrast >= 0)) throw Error("peg002: min_peg_contrast must be >= 0");
  if (!(grip_search_px > 0)) throw Error("peg002: grip_search_px must be > 0");
  for (const auto& [axis, v] : approach_mm) {
    if (!std::isfinite(v)) throw Error("peg002: approach_mm." + axis + " is not finite");
  }
  if (!(edge_max_offset_px > 0)) throw Error("peg002: edge_max_offset_px must be > 0");
  if (!(min_edge_length_px > 0)) throw Error("peg002: min_edge_length_px must be > 0");
  if (!(max_calibration_residual_px > 0)) throw Error("peg002: max_calibration_residual_px must be > 0");
  if (!(max_registration_error_px > 0)) throw Error("peg002: max_registration_error_px must be > 0");
  if (!(align_tolerance_mm > 0)) throw Error("peg002: align_tolerance_mm must be > 0");
  if (!(rod_diameter_mm > hole_diameter_mm)) throw Error("peg002: rod_diameter_mm must exceed hole_diameter_mm");
  if (!(side_search_px > 0)) throw Error("peg002: side_search_px must be > 0");
  if (side_frames < 1 || side_frames > 20) throw Error("peg002: side_frames must be in [1, 20]");
  if (max_align_cycles < 1) throw Error("peg002: max_align_cycles must be >= 1");
  if (!(hole_diameter_mm > peg_diameter_mm) || !(peg_diameter_mm > 0)) {
    throw Error("peg002: hole_diameter_mm must exceed peg_diameter_mm > 0");
  }
  if (!(sigma_factor >= 0) || !(marker_sigma_px >= 0)) throw Error("peg002: sigma_factor and marker_sigma_px must be >= 0");
  if (!(insertion_depth_mm > 0)) throw Error("peg002: insertion_depth_mm must be > 0");
  if (!(entrance_gap_mm >= 0 && entrance_gap_mm < 5)) throw Error("peg002: entrance_gap_mm must be in [0, 5)");
  if (!(move_time_factor >= 1) || !(move_time_margin_s >= 0)) throw Error("peg002: move time factor must be >= 1, margin >= 0");
  if (!(target_tolerance_steps >= 0.5)) throw Error("peg002: target_tolerance_steps must be >= 0.5");
  virtual_calibration.check();
  if (!(camera_rotation_sigma_deg > 0) || !(camera_position_sigma_mm > 0)) {
    throw Error("peg002: camera_rotation_sigma_deg and camera_position_sigma_mm must be > 0");
  }
  if (!(edge_blur_px >= 0) || !(min_edge_step > 0)) throw Error("peg002: edge_blur_px must be >= 0, min_edge_step > 0");
  registration.check();
  if (!(marker_search_px > 0)) throw Error("peg002: marker_search_px must be > 0");
  marker.check();
  marker_points.check();
}

Peg002TruthError peg002_truth_error(const Scene& true_scene, const std::string& rod, const std::string& peg) {
  const SceneModel& r = true_scene.model(rod);
  const SceneModel& p = true_scene.model(peg);
  // The hole frame: the rod's model frame at its hole_centre datum (+Y along the hole axis).
  const Eigen::Vector3d hole = r.model->datum("hole_centre").point;
  Peg002TruthError e;
  e.tip_in_hole_mm = r.world_from_model.inverse() * datum_point(p, "tip") - hole;
  return e;
}

// ---------------------------------------------------------------------------------------------
// Construction

Peg002Procedure::Peg002Procedure(hw::Bench& bench, const hw::BenchConfig& config, Peg002Calibration calibration,
                                 Session* session, Peg002Options options)
    : bench_(bench), config_(config), calibration_(std::move(calibration)), options_(std::move(options)),
      log_(session, *this) {
  options_.check();
  if (bench_.simulated()) simulated_ = dynamic_cast<const hw::SimulatedBench*>(&bench_);
  const hw::StageConfig* carrier = nullptr;
  const hw::StageConfig* object = nullptr;
  for (const auto& s : config_.stages) {
    for (const auto& ax : s.axes) {
      initial_[ax.drive.name] = ax.drive.initial_position;
      max_speed_[ax.drive.name] = ax.drive.max_speed;
      resolution_[ax.drive.name] = ax.drive.resolution;
    }
    if (s.role == hw::StageRole::kCarrier && !carrier) carrier = &s;
    if (s.role == hw::StageRole::kObjectStage && !object) object = &s;
    if (s.role == hw::StageRole::kGripper && jaws_axis_.empty()) {
      if (s.axes.size() != 1) throw Error("peg002: the gripper '" + s.name + "' needs one axis (the jaws' opening)");
      jaws_axis_ = s.axes[0].drive.name;
    }
  }
  if (!carrier) throw Error("peg002: the bench '" + config_.name + "' has no carrier stage");
  if (!object) throw Error("peg002: the bench '" + config_.name + "' has no object stage");
  if (jaws_axis_.empty()) throw Error("peg002: the bench '" + config_.name + "' has no gripper");
  if (carrier->axes.size() != 3) throw Error("peg002: the carrier '" + carrier->name + "' needs 3 axes");
  for (const std::string& m : {options_.gripper, options_.peg}) {
    if (!contains(carrier->carries_models, m)) throw Error("peg002: the carrier '" + carrier->name + "' must carry " + m);
  }
  if (!contains(carrier->carries_cameras, options_.ccd3)) {
    throw Error("peg002: the carrier '" + carrier->name + "' must carry the eye-in-hand camera " + options_.ccd3);
  }
  for (const std::string& m : {options_.rod, options_.block}) {
    if (!contains(object->carries_models, m)) throw Error("peg002: the object stage '" + object->name + "' must carry " + m);
  }
  // The carrier's axes by the world axis each runs nearest to.
  std::array<bool, 3> taken{false, false, false};
  for (const auto& ax : carrier->axes) {
    if (ax.drive.kind != hw::AxisKind::kTranslation) throw Error("peg002: carrier axis '" + ax.drive.name + "' is not a translation");
    int k = 0;
    ax.direction.cwiseAbs().maxCoeff(&k);
    if (taken[k]) throw Error("peg002: two carrier axes run along the same world axis");
    taken[k] = true;
    carrier_axes_[k] = ax.drive.name;
    carrier_direction_[k] = ax.direction;
  }
  for (const auto& ax : object->axes) {
    if (ax.drive.kind == hw::AxisKind::kTranslation && std::abs(ax.direction.z()) > 0.9) {
      object_z_axis_ = ax.drive.name;
      object_z_direction_ = ax.direction;
    }
  }
  if (object_z_axis_.empty()) throw Error("peg002: the object stage '" + object->name + "' has no axis along Z_w");
  for (const std::string& cam : {options_.ccd1, options_.ccd2, options_.ccd3}) {
    if (!config_.nominal.has_camera(cam)) throw Error("peg002: the bench has no camera '" + cam + "'");
  }
  for (const std::string& m : {options_.rod, options_.block, options_.gripper, options_.peg}) {
    if (!config_.nominal.has_model(m)) throw Error("peg002: the bench has no model '" + m + "'");
  }
  for (const auto& [axis, v] : options_.approach_mm) {
    if (std::find(carrier_axes_.begin(), carrier_axes_.end(), axis) == carrier_axes_.end()) {
      throw Error("peg002: approach_mm names '" + axis + "', which is not an axis of the carrier");
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Helpers

Eigen::Vector3d Peg002Procedure::carrier_displacement() const {
  Eigen::Vector3d d = Eigen::Vector3d::Zero();
  for (int k = 0; k < 3; ++k) {
    const std::string& a = carrier_axes_[k];
    d += (bench_.motion().status(a).position - initial_.at(a)) * carrier_direction_[k];
  }
  return d;
}

Eigen::Vector3d Peg002Procedure::object_displacement() const {
  return (bench_.motion().status(object_z_axis_).position - initial_.at(object_z_axis_)) * object_z_direction_;
}

Camera Peg002Procedure::ccd3_now() const {
  Camera c = config_.nominal.camera(options_.ccd3);
  const Eigen::Vector3d d = carrier_displacement();
  if (virtual_) {
    c.intrinsics = options_.hold_intrinsics ? intrinsics_ : virtual_->intrinsics;
    c.cam_from_world = ccd3_from_world_calibrated_ * Eigen::Translation3d(-(d - carrier_at_calibration_));
  } else {
    c.intrinsics = intrinsics_;
    c.cam_from_world = c.cam_from_world * Eigen::Translation3d(-d);
  }
  return c;
}

Scene Peg002Procedure::believed_scene() const {
  Scene s = config_.nominal;
  const Eigen::Vector3d carrier = carrier_displacement(), object = object_displacement();
  const Eigen::Isometry3d rod_from_block =
      config_.nominal.model(options_.rod).world_from_model.inverse() * config_.nominal.model(options_.block).world_from_model;
  for (auto& m : s.models) {
    if (m.name == options_.gripper || m.name == options_.peg) {
      m.world_from_model = Eigen::Translation3d(carrier) * m.world_from_model;
    } else if (m.name == options_.rod || m.name == options_.block) {
      if (rod_registered_) {
        const Eigen::Isometry3d rod = Eigen::Translation3d(object - object_at_registration_) * world_from_rod_;
        m.world_from_model = m.name == options_.rod ? rod : rod * rod_from_block;
      } else {
        m.world_from_model = Eigen::Translation3d(object) * m.world_from_model;
      }
    }
  }
  for (auto& c : s.cameras) {
    if (c.name == options_.ccd3) c = ccd3_now();
  }
  return s;
}

std::optional<nlohmann::json> Peg002Procedure::truth_json() const {
  if (!simulated_) return std::nullopt;
  const Scene truth = simulated_->world().true_scene();
  const Peg002TruthError e = peg002_truth_error(truth, options_.rod, options_.peg);
  // The true hole centre minus the true tip (world), under the names the estimates use.
  const Eigen::Vector3d d = datum_point(truth.model(options_.rod), "hole_centre") - datum_point(truth.model(options_.peg), "tip");
  return nlohmann::json{{"errors", {{"dx_um", 1000 * d.x()}, {"dy_um", 1000 * d.y()}, {"dz_um", 1000 * d.z()}}},
                        {"tip_in_hole_um", um_json(e.tip_in_hole_mm)},
                        {"hole_world_mm", vec_json(datum_point(truth.model(options_.rod), "hole_centre"))},
                        {"tip_world_mm", vec_json(datum_point(truth.model(options_.peg), "tip"))},
                        {"lateral_um", 1000 * e.lateral_mm()},
                        {"time_s", simulated_->world().clock().now_s()}};
}

std::optional<Peg002TruthError> Peg002Procedure::truth_now() const {
  if (!simulated_) return std::nullopt;
  return peg002_truth_error(simulated_->world().true_scene(), options_.rod, options_.peg);
}

std::optional<double> Peg002Procedure::registration_truth_px() const {
  if (!simulated_ || !rod_registered_) return std::nullopt;
  const Scene truth = simulated_->world().true_scene();
  const Camera true_cam = simulated_->world().true_camera(options_.ccd3);
  const Scene believed = believed_scene();
  const Camera& cam = believed.camera(options_.ccd3);
  double sum = 0;
  int n = 0;
  auto add = [&](const std::string& model, const std::string& datum) {
    const Eigen::Vector2d est = cam.project(datum_point(believed.model(model), datum));
    const Eigen::Vector2d tru = true_cam.project(datum_point(truth.model(model), datum));
    if (!est.allFinite() || !tru.allFinite()) return;
    sum += (est - tru).norm();
    ++n;
  };
  // Paper 002 §VI.A(2)'s feature points (the block's front corners, the rod's two horizontal edge
  // points) and the hole centre.
  for (const char* d : {"hole_centre", "edge_point_1", "edge_point_2"}) add(options_.rod, d);
  for (const char* d : {"corner_1", "corner_2", "corner_5", "corner_6"}) add(options_.block, d);
  if (n == 0) return std::nullopt;
  return sum / n;
}

void Peg002Procedure::log_estimate(const std::string& what, const nlohmann::json& errors, nlohmann::json extra) {
  record_estimate(log_, what, errors, extra, truth_json());
}

cv::Mat Peg002Procedure::grab(const std::string& camera) {
  hw::Frame frame = bench_.camera(camera).grab();  // a lost frame throws, failing the procedure
  if (frame.image.empty()) throw Error("camera '" + camera + "' delivered an empty frame");
  cv::Mat grey = tracking::to_grey8(frame.image, "peg002: camera '" + camera + "'");
  observe_frame(camera, grey);
  if (options_.save_frames) log_.save_frame(camera, grey, truth_json());
  return grey;
}

void Peg002Procedure::move_axes(const std::vector<std::pair<std::string, double>>& targets, const std::string& why) {
  hw::MotionLayer& motion = bench_.motion();
  const AxisTargets approved = approved_targets(targets, why);
  // Long moves go in pieces within each axis's largest step; axes already there are left alone.
  bool more = true;
  while (more) {
    more = false;
    std::vector<std::pair<std::string, double>> piece;
    for (const auto& [axis, target] : approved) {
      const hw::AxisStatus before = motion.status(axis);
      const double max_step = motion.limits(axis).max_step;
      double to = target;
      if (std::abs(target - before.target) > max_step) {
        to = before.target + std::copysign(max_step, target - before.target);
        more = true;
      }
      if (to == before.target && std::abs(before.position - to) <= options_.target_tolerance_steps * resolution_.at(axis)) continue;
      piece.push_back({axis, to});
    }
    confirmed_move(bench_, log_, piece, why,
                   {options_.move_time_factor, options_.move_time_margin_s, options_.target_tolerance_steps}, max_speed_,
                   resolution_);
  }
}

// ---------------------------------------------------------------------------------------------
// The stages

void Peg002Procedure::do_step() {
  try {
    switch (phase_) {
      case Phase::kGrip:
        if (const auto m = calibration_.missing(); !m.empty()) {
          std::string s;
          for (const auto& x : m) s += (s.empty() ? "" : ", ") + x;
          throw Error("peg002 cannot start: the calibration lacks " + s);
        }
        grip();
        break;
      case Phase::kTransport:
        transport();
        break;
      case Phase::kIntrinsics:
        intrinsics();
        break;
      case Phase::kVirtualCalibration:
        calibrate_virtual();
        break;
      case Phase::kAlignX:
        if (align(0)) phase_ = Phase::kAlignZ;
        break;
      case Phase::kAlignZ:
        if (align(2)) {
          if (!at_entrance_ && options_.entrance_gap_mm > 0) {
            phase_ = Phase::kToEntrance;
          } else {
            phase_ = options_.side_camera_z ? Phase::kSideZ : Phase::kGoNoGo;
          }
        }
        break;
      case Phase::kSideZ:
        if (align_z_in_side_camera()) phase_ = Phase::kGoNoGo;
        break;
      case Phase::kToEntrance:
        to_entrance();
        break;
      case Phase::kGoNoGo:
        go_no_go();
        break;
      case Phase::kInsert:
        insert();
        break;
      case Phase::kDone:
        break;
    }
  } catch (...) {
    // Phase 3's truth at the moment it stopped, for the trial's statistics.
    if (!final_truth_ && phase_ >= Phase::kAlignX) final_truth_ = truth_now();
    throw;
  }
}

void Peg002Procedure::measure_grip(const std::string& camera, const cv::Mat& image) {
  const Scene scene = believed_scene();
  const Camera& cam = scene.camera(camera);
  const SceneModel& peg = scene.model(options_.peg);
  const SceneModel& gripper = scene.model(options_.gripper);
  // The world axis across the peg this camera sees best (CCD-1 from above: X; CCD-2 from the
  // side: Z): the one of X, Z most perpendicular to the view direction.
  const Eigen::Vector3d view = cam.cam_from_world.rotation().row(2).transpose();
  const int w = std::abs(view.x()) < std::abs(view.z()) ? 0 : 2;
  const Eigen::Vector3d axis_w = Eigen::Vector3d::Unit(w);
  // The gripper's axis: the sleeve's two silhouette edges over a stretch behind the jaws and the
  // marker (gripper frame y in [-8, -4] mm: inside CCD-2's frame at the feeding position, clear of
  // the plate, whose face lies on the sleeve's bottom silhouette for y in [-3.6, -1]).
  const double r = options_.marker_points.tip_geometry.sleeve_radius_mm;
  const Eigen::Vector3d tip_g = datum_point(gripper, "tip");
  const Eigen::Vector2d tip_px = cam.project(tip_g);
  double sleeve_px = 0.0;
  Eigen::Vector2d n(0, 0);
  const cv::Mat smooth = tracking::smoothed_for_edge_search(image, options_.edge_blur_px);
  for (double side : {-1.0, 1.0}) {
    Eigen::Vector3d a(0, -8.0, 0), b(0, -4.0, 0);
    a(w) = b(w) = side * r;
    const Eigen::Vector2d pa = cam.project(gripper.world_from_model * a), pb = cam.project(gripper.world_from_model * b);
    if (!pa.allFinite() || !pb.allFinite()) throw Error("missing features: the gripper is outside " + camera + "'s view");
    // The sleeve's shaded underside meets the dark background in a step of about 13 grey levels
    // (CCD-2): too faint for Canny's thresholds, plain for the steepest change along profiles.
    std::string why;
    const auto segment = tracking::search_profile_edge(smooth, pa, pb, options_.grip_search_px, options_.min_edge_step, why);
    if (!segment) throw Error("missing features: the gripper sleeve's edge in " + camera + ": " + why);
    const Line2d found = Line2d::through_points((*segment)[0], (*segment)[1]);
    // The measured edge's shift from the predicted one, along the predicted normal, at the tip.
    const Line2d expected = Line2d::through_points(pa, pb);
    n = expected.normal();
    const Eigen::Vector2d q = expected.project(tip_px);
    sleeve_px += -0.5 * found.signed_distance(q) * (found.normal().dot(n) >= 0 ? 1.0 : -1.0);
  }
  // The peg's free stretch (from the jaws' end to its tip): contrast and centreline across n.
  const Eigen::Vector3d peg_tip = datum_point(peg, "tip");
  const Eigen::Vector2d pb = cam.project(peg_tip);
  const double depth = (cam.cam_from_world * peg_tip).z();
  const double radius_px = 0.5 * options_.peg_diameter_mm * cam.pinhole().fx / depth;
  // At each station the profile across the peg spans the uncalibrated fixed camera's error
  // (tens of px); the peg is the strongest departure from the profile's median, and its
  // centreline the contrast's centroid within its radius of that peak.
  const double search = options_.grip_search_px;
  double contrast = 0;
  std::vector<double> ts, offsets;
  for (int k = 0; k < 15; ++k) {
    const double t = 0.1 + 0.6 * k / 14.0;
    const Eigen::Vector2d c = tip_px + t * (pb - tip_px);
    std::vector<double> xs, gs;
    for (double x = -search; x <= search; x += 0.5) {
      xs.push_back(x);
      gs.push_back(grey_at(image, c + x * n));
    }
    std::vector<double> sorted = gs;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2), sorted.end());
    const double bg = sorted[sorted.size() / 2];
    std::size_t peak = 0;
    for (std::size_t i = 0; i < gs.size(); ++i) {
      if (std::abs(gs[i] - bg) > std::abs(gs[peak] - bg)) peak = i;
    }
    contrast += std::abs(gs[peak] - bg) / 15.0;
    // The centroid in a window centred on itself (three passes from the peak), so that the
    // window's truncation does not pull it towards the sampled peak.
    double centre = xs[peak];
    double sw = 0;
    for (int pass = 0; pass < 3; ++pass) {
      double swx = 0;
      sw = 0;
      for (double x = centre - radius_px - 2; x <= centre + radius_px + 2 + 1e-9; x += 0.25) {
        const double gv = std::abs(grey_at(image, c + x * n) - bg);
        sw += gv;
        swx += gv * x;
      }
      if (sw > 0) centre = swx / sw;
    }
    if (sw > 0 && std::abs(gs[peak] - bg) >= options_.min_peg_contrast) {
      ts.push_back(t);
      offsets.push_back(centre);
    }
  }
  if (contrast < options_.min_peg_contrast || ts.size() < 5) {
    throw Error("missing features: " + camera + " does not see the peg between the jaws (contrast " +
                std::to_string(contrast) + " < " + std::to_string(options_.min_peg_contrast) + ")");
  }
  // The centreline's offset: the median over the stations (the nominal tip may lie beyond the
  // real one, so the last stations can miss the peg; its tilt moves it < 0.1 px over the stretch).
  std::vector<double> sorted_offsets = offsets;
  std::nth_element(sorted_offsets.begin(), sorted_offsets.begin() + static_cast<long>(sorted_offsets.size() / 2),
                   sorted_offsets.end());
  const double peg_px = sorted_offsets[sorted_offsets.size() / 2];
  // px per mm of world motion along axis_w, across the peg.
  const double px_per_mm = (cam.project(peg_tip + 0.001 * axis_w) - pb).dot(n) / 0.001;
  if (!(std::abs(px_per_mm) > 1.0)) throw Error("peg002: " + camera + " does not see the world's " + (w == 0 ? "X" : "Z"));
  const double offset_mm = (peg_px - sleeve_px) / px_per_mm;
  grip_offset_mm_(w) = offset_mm;
  auto truth = truth_json();
  if (truth) {
    // The true grip offset: the true tip relative to the true gripper tip, minus the nominal one.
    const Scene t = simulated_->world().true_scene();
    const Eigen::Vector3d g = datum_point(t.model(options_.peg), "tip") - datum_point(t.model(options_.gripper), "tip") -
                              (peg_tip - tip_g);
    (*truth)["grip_offset_um"] = um_json(g);
  }
  log_.log(record_kind::kMeasurement, {{"what", "peg in the jaws"}, {"camera", camera}, {"contrast", contrast},
                                       {"tip_px", {tip_px.x(), tip_px.y()}}, {"peg_tip_px", {pb.x(), pb.y()}},
                                       {"normal", {n.x(), n.y()}}, {"px_per_mm", px_per_mm}, {"offsets_px", offsets},
                                       {"peg_offset_px", peg_px}, {"sleeve_offset_px", sleeve_px},
                                       {std::string("grip_offset_") + (w == 0 ? "x" : "z") + "_um", 1000 * offset_mm}},
           truth);
}

void Peg002Procedure::grip() {
  enter_stage("grip (eye-to-hand CCD-1, CCD-2)");
  move_axes({{jaws_axis_, options_.jaw_open_mm}}, "open the jaws");
  for (const std::string& cam : {options_.ccd1, options_.ccd2}) measure_grip(cam, grab(cam));
  move_axes({{jaws_axis_, options_.jaw_grip_mm}}, "close the jaws on the peg");
  phase_ = Phase::kTransport;
}

void Peg002Procedure::transport() {
  enter_stage("transport to the approach position");
  std::vector<std::pair<std::string, double>> targets;
  for (const std::string& axis : carrier_axes_) {
    const auto it = options_.approach_mm.find(axis);
    targets.push_back({axis, it != options_.approach_mm.end() ? it->second : initial_.at(axis)});
  }
  move_axes(targets, "carry the peg to the approach position");
  phase_ = Phase::kIntrinsics;
}

void Peg002Procedure::intrinsics() {
  enter_stage("intrinsics (Zhang)");
  if (!calibration_.board_views.empty()) {
    const Camera& nominal = config_.nominal.camera(options_.ccd3);
    zhang_ = calib::calibrate_intrinsics(calibration_.board_views, cv::Size(nominal.width, nominal.height),
                                         calibration_.intrinsics_options);
    intrinsics_ = zhang_->intrinsics();
    log_.log(record_kind::kEstimate, {{"what", "CCD-3 intrinsics (Zhang)"}, {"views", calibration_.board_views.size()},
                                      {"rms_px", zhang_->rms_px}, {"fx", intrinsics_.fx}, {"fy", intrinsics_.fy},
                                      {"cx", intrinsics_.cx}, {"cy", intrinsics_.cy}});
  } else {
    intrinsics_ = *calibration_.intrinsics;
    log_.log(record_kind::kNote, {{"note", "CCD-3 intrinsics as given"}, {"fx", intrinsics_.fx}, {"fy", intrinsics_.fy}});
  }
  phase_ = Phase::kVirtualCalibration;
}

void Peg002Procedure::calibrate_virtual() {
  enter_stage("virtual calibration (step-wise, eqs 9-12)");
  const cv::Mat image = grab(options_.ccd3);
  const Scene scene = believed_scene();  // nominal parts, CCD-3 with the Zhang intrinsics
  const Camera& cam = scene.camera(options_.ccd3);
  EdgePairSearchOptions search;
  search.max_offset_px = options_.edge_max_offset_px;
  search.min_edge_length_px = options_.min_edge_length_px;
  search.edge_blur_px = options_.edge_blur_px;
  search.min_edge_step = options_.min_edge_step;
  const std::vector<EdgePairCandidate> candidates =
      find_edge_pairs(image, cam, peg002_model_edges(scene, options_.ccd3, options_.block, options_.rod), search);
  const calib::LinePairSet pairs = line_pairs_of(candidates);
  nlohmann::json found = nlohmann::json::array(), missed = nlohmann::json::array();
  for (const EdgePairCandidate& c : candidates) {
    if (c.found) {
      found.push_back({{"edge", c.edge.name}, {"p1", {(*c.found)[0].x(), (*c.found)[0].y()}},
                       {"p2", {(*c.found)[1].x(), (*c.found)[1].y()}}, {"offset_px", c.offset_px}});
    } else if (c.in_view) {
      missed.push_back({{"edge", c.edge.name}, {"why", c.why}});
    }
  }
  counts_.calibration_pairs = static_cast<int>(pairs.pairs.size());
  log_.log(record_kind::kMeasurement, {{"what", "line pairs for the virtual calibration"}, {"found", found}, {"not_found", missed}},
           truth_json());
  if (pairs.pairs.size() < 4) {
    throw Error("missing features: only " + std::to_string(pairs.pairs.size()) +
                " edges of the block and rod were found in " + options_.ccd3 + " (4 needed for the virtual calibration)");
  }
  const calib::VirtualPsi start = calib::psi_from_pinhole(intrinsics_, cam.cam_from_world);
  virtual_ = calib::calibrate_virtual_camera(pairs, intrinsics_, start, options_.virtual_calibration);
  // The step-wise calibration estimates the focal lengths with the pose; the block's few visible
  // edges, nearly in one plane, let focal length trade against distance (measured here: 6 % and
  // 3.7 mm along the view, 2026-12-17). The pose used is therefore the one refined with Zhang's
  // intrinsics held; the step-wise result is logged beside it.
  const calib::PoseFromLinesResult held =
      calib::refine_pose_from_lines(pairs, intrinsics_, cam.cam_from_world, deg_to_rad(options_.camera_rotation_sigma_deg),
                                    options_.camera_position_sigma_mm);
  const Eigen::Isometry3d pose = held.cam_from_world;
  const double pose_rms_px = held.rms_px;
  ccd3_from_world_calibrated_ = options_.hold_intrinsics ? pose : virtual_->cam_from_world;
  carrier_at_calibration_ = carrier_displacement();
  nlohmann::json stages = nlohmann::json::array();
  for (const auto& s : virtual_->stages) stages.push_back({{"name", s.name}, {"iterations", s.iterations}, {"rms_after_px", s.rms_after_px}});
  const Eigen::Vector3d moved = ccd3_from_world_calibrated_.inverse().translation() - cam.cam_from_world.inverse().translation();
  log_estimate("virtual camera (step-wise)", {{"residual_px", virtual_->residual_px}},
               {{"pairs", pairs.pairs.size()}, {"stages", stages}, {"eye_from_nominal_um", um_json(moved)},
                {"alpha_x", virtual_->psi.alpha_x}, {"alpha_y", virtual_->psi.alpha_y},
                {"pose_with_zhang_intrinsics_rms_px", pose_rms_px},
                {"eye_with_zhang_intrinsics_from_nominal_um",
                 um_json(pose.inverse().translation() - cam.cam_from_world.inverse().translation())}});
  const double used_rms = options_.hold_intrinsics ? pose_rms_px : virtual_->residual_px;
  if (!(used_rms <= options_.max_calibration_residual_px)) {
    throw Error("virtual calibration residual " + std::to_string(used_rms) + " px exceeds " +
                std::to_string(options_.max_calibration_residual_px) + " px");
  }
  measure("registration at the approach position");
  phase_ = Phase::kAlignX;
}

void Peg002Procedure::measure(const std::string& what) {
  const cv::Mat image = grab(options_.ccd3);
  const Scene scene = believed_scene();
  const Camera& cam = scene.camera(options_.ccd3);
  // The registration servo: the rod from its last pose (moved with the object stage).
  const tracking::RegistrationResult r =
      tracking::register_scene_model(scene, options_.ccd3, options_.rod, image, nullptr, options_.registration);
  ++counts_.registrations;
  last_e_av_px_ = r.e_av_px;
  if (r.lost) throw Error("lost registration of the " + options_.rod + " (" + what + "): " + r.lost_reason);
  if (!(r.e_av_px <= options_.max_registration_error_px)) {
    throw Error("lost registration of the " + options_.rod + " (" + what + "): e_av " + std::to_string(r.e_av_px) +
                " px exceeds " + std::to_string(options_.max_registration_error_px) + " px");
  }
  world_from_rod_ = r.world_from_model;
  object_at_registration_ = object_displacement();
  rod_registered_ = true;
  hole_ = world_from_rod_ * scene.model(options_.rod).model->datum("hole_centre").point;
  // The twist's translation part is the motion of the model origin; the hole centre's offset
  // from it turns the rotation part into translation too.
  {
    const Eigen::Vector3d arm = hole_ - world_from_rod_.translation();
    Eigen::Matrix<double, 3, 6> j;
    j.leftCols<3>().setIdentity();
    j.rightCols<3>() << 0, arm.z(), -arm.y(), -arm.z(), 0, arm.x(), arm.y(), -arm.x(), 0;
    hole_covariance_ = j * r.covariance * j.transpose();
  }

  registration_error_px_ = registration_truth_px();
  log_.log(record_kind::kMeasurement, {{"what", "registration (" + what + ")"}, {"e_av_px", r.e_av_px},
                                       {"registration_error_px_truth", registration_error_px_ ? nlohmann::json(*registration_error_px_) : nlohmann::json()}},
           truth_json());
  // The tip. Eye-in-hand, it is rigid with CCD-3: at the hole's entrance, where the peg stands
  // in front of the rod's grey face and its end no longer shows against the dark, the tip is the
  // median of what the approach position's frames measured in CCD-3's frame.
  nlohmann::json tip_json;
  if (at_entrance_ && !tips_in_ccd3_.empty()) {
    Eigen::Vector3d median;
    for (int i = 0; i < 3; ++i) {
      std::vector<double> v;
      for (const auto& t : tips_in_ccd3_) v.push_back(t(i));
      std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
      median(i) = v[v.size() / 2];
    }
    tip_ = cam.cam_from_world.inverse() * median;
    tip_json = {{"source", "the approach position's measurements, in CCD-3's frame"}, {"measurements", tips_in_ccd3_.size()}};
  } else {
    tip_ = measure_tip(image, scene, cam, tip_json);
    tips_in_ccd3_.push_back(cam.cam_from_world * tip_);
  }
  tip_mm_per_px_ = (cam.cam_from_world * tip_).z() / cam.pinhole().fx;

  const Eigen::Vector3d e = hole_ - tip_;
  nlohmann::json extra = {{"e_av_px", r.e_av_px}, {"iterations", r.iterations}, {"features", r.feature_count},
                          {"inliers", r.inlier_count}, {"hole_world_mm", vec_json(hole_)}, {"tip_world_mm", vec_json(tip_)},
                          {"tip", tip_json},
                          {"hole_sigma_um", {1000 * std::sqrt(std::max(0.0, hole_covariance_(0, 0))),
                                             1000 * std::sqrt(std::max(0.0, hole_covariance_(1, 1))),
                                             1000 * std::sqrt(std::max(0.0, hole_covariance_(2, 2)))}}};
  if (registration_error_px_) extra["registration_error_px_truth"] = *registration_error_px_;
  if (simulated_) {
    // The hole centre as registered, as the true camera shows it, and where the calibrated camera
    // puts the true one.
    const Eigen::Vector3d true_hole = datum_point(simulated_->world().true_scene().model(options_.rod), "hole_centre");
    const Eigen::Vector2d reg = cam.project(hole_), seen = simulated_->world().true_camera(options_.ccd3).project(true_hole),
                          believed = cam.project(true_hole);
    extra["hole_px_truth"] = {{"registered", {reg.x(), reg.y()}}, {"seen", {seen.x(), seen.y()}}, {"in_calibrated_camera", {believed.x(), believed.y()}}};
  }
  log_estimate(what, {{"dx_um", 1000 * e.x()}, {"dy_um", 1000 * e.y()}, {"dz_um", 1000 * e.z()}}, extra);
}

Eigen::Vector3d Peg002Procedure::measure_tip(const cv::Mat& image, const Scene& scene, const Camera& cam, nlohmann::json& info) {
  // The tip. First from the marker (paper 002 §V.A): T1..T3 near where the calibrated camera puts
  // the gripper's datums, onto the plate by ray casting, T' and the gripper tip, plus the grip.
  // CCD-3's frame holds the plate's wings (T1, T3) only at the low end of the zoom (5 um/px) on
  // this bench; where the marker is not found, the peg's own tip in the image gives it instead.
  const SceneModel& gripper = scene.model(options_.gripper);
  const Eigen::Vector3d grip = datum_point(scene.model(options_.peg), "tip") - datum_point(gripper, "tip") +
                               (options_.correct_grip ? grip_offset_mm_ : Eigen::Vector3d(Eigen::Vector3d::Zero()));
  tracking::MarkerSearch search;
  const auto& names = options_.marker_points.datum_names;
  for (int k = 0; k < 3; ++k) search.predicted[k] = cam.project(datum_point(gripper, names[k]));
  tracking::MarkerDetection det;
  if (options_.use_marker) {
    det = tracking::detect_triangle_marker(image, search, options_.marker);
  } else {
    det.failure = "not used (use_marker off)";
  }
  if (det.ok()) {
    tracking::RayCaster caster(scene);
    const tracking::MarkerPoints mp =
        tracking::recover_marker_points(caster, caster.model_index(options_.gripper), cam, det.t, options_.marker_points);
    info = {{"source", "marker"}, {"t_prime_world_mm", vec_json(mp.t_prime_world)},
            {"marker_px", {{det.t[0].x(), det.t[0].y()}, {det.t[1].x(), det.t[1].y()}, {det.t[2].x(), det.t[2].y()}}}};
    return mp.tip_world + grip;
  }
  log_.log(record_kind::kNote, {{"note", "marker not found: " + det.failure}});
  const Eigen::Vector3d tip = peg_tip_from_image(image, scene, cam, grip, info);
  info["source"] = "peg tip (marker: " + det.failure + ")";
  return tip;
}

Eigen::Vector3d Peg002Procedure::peg_tip_from_image(const cv::Mat& image, const Scene& scene, const Camera& cam,
                                                    const Eigen::Vector3d& grip, nlohmann::json& info) const {
  // The peg's two silhouette edges near the prediction give its axis in the image; along the axis
  // the end of the bright peg is the image of its end-face rim's highest point, tip + (0, 0, r)
  // seen from above at 45 deg. Its ray meets the plane y = the tip's y (the gripper's place on
  // the carrier and the grip): one view cannot tell depth along the ray.
  const SceneModel& gripper = scene.model(options_.gripper);
  const Eigen::Vector3d tip = datum_point(gripper, "tip") + grip;
  const double r = 0.5 * options_.peg_diameter_mm;
  const Eigen::Vector3d rim = tip + Eigen::Vector3d(0, 0, r);
  const Eigen::Vector2d pe = cam.project(rim), pback = cam.project(tip + Eigen::Vector3d(0, -0.6, r));
  if (!pe.allFinite() || !pback.allFinite()) throw Error("missing features: the peg's tip is outside " + options_.ccd3 + "'s view");
  const double r_px = r * cam.pinhole().fx / (cam.cam_from_world * tip).z();
  const double m = options_.marker_search_px;
  // The axis from profiles across the peg's free stretch (the midpoints of its two silhouettes),
  // short of the predicted end, which may lie beyond the real one.
  tracking::RodAxisSearch search;
  search.from = pback;
  search.to = pe - 0.15 * (pe - pback);
  search.search_px = m;
  search.expected_width_px = 2 * r_px;
  search.min_step = options_.min_peg_contrast / 3;
  const tracking::RodAxis found = tracking::find_bright_rod_axis(image, search);
  if (!found.ok()) throw Error("missing features: the peg's silhouettes in " + options_.ccd3 + ": " + found.failure);
  const Line2d& axis = found.axis;
  const double width_px = found.width_px;
  // The end: the steepest fall of brightness along the axis, within the search from the prediction.
  tracking::RodEndSearch end_search;
  end_search.around = pe;
  end_search.search_px = m;
  end_search.min_step = options_.min_peg_contrast / 3;
  const tracking::RodEnd end = tracking::find_bright_rod_end(image, axis, end_search);
  if (!end.ok()) throw Error("missing features: the peg's tip in " + options_.ccd3 + " has no edge (" + end.failure + ")");
  const Eigen::Vector2d end_px = end.end_px;
  const Ray ray = cam.unproject(end_px);
  if (std::abs(ray.direction.y()) < 1e-6) throw Error("peg002: CCD-3 looks across the peg");
  const Eigen::Vector3d on_rim = ray.origin + ((rim.y() - ray.origin.y()) / ray.direction.y()) * ray.direction;
  info = {{"end_px", {end_px.x(), end_px.y()}}, {"width_px", width_px}, {"axis_rms_px", found.rms_px},
          {"axis_stations", found.used}, {"predicted_px", {pe.x(), pe.y()}}, {"edge_step", end.step}};
  if (simulated_) {
    // Where the true camera shows the true rim point, and where the calibrated camera puts it:
    // the image measurement's own error against the calibration's.
    const Eigen::Vector3d true_rim = datum_point(simulated_->world().true_scene().model(options_.peg), "tip") + Eigen::Vector3d(0, 0, r);
    const Eigen::Vector2d seen = simulated_->world().true_camera(options_.ccd3).project(true_rim), believed = cam.project(true_rim);
    info["truth"] = {{"rim_px", {seen.x(), seen.y()}}, {"rim_px_in_calibrated_camera", {believed.x(), believed.y()}}};
  }
  return on_rim - Eigen::Vector3d(0, 0, r);
}

bool Peg002Procedure::align(int k) {
  const bool x = k == 0;
  enter_stage(x ? "align X" : "align Z");
  int& count = x ? counts_.align_x : counts_.align_z;
  if (count > 0) measure(x ? "after an X move" : "after a Z move");
  ++count;
  const double e = (hole_ - tip_)(k);  // hole minus tip along world X or Z
  if (std::abs(e) < options_.align_tolerance_mm) return true;
  if (count - pass_start_[x ? 0 : 1] > options_.max_align_cycles) {
    throw Error(std::string(x ? "X" : "Z") + " alignment did not converge below " +
                std::to_string(1000 * options_.align_tolerance_mm) + " um within " +
                std::to_string(options_.max_align_cycles) + " cycles (last error " + std::to_string(1000 * e) + " um)");
  }
  if (x) {
    // The carrier takes the peg (and CCD-3) to the hole.
    const std::string& axis = carrier_axes_[0];
    const double step = e / carrier_direction_[0].x();
    move_axes({{axis, bench_.motion().status(axis).target + step}}, "align X: tip onto the hole axis");
  } else {
    // The assembly stage takes the rod (and the hole) to the tip (paper 002: the rod moves along Z_w).
    const double step = -e / object_z_direction_.z();
    move_axes({{object_z_axis_, bench_.motion().status(object_z_axis_).target + step}}, "align Z: hole onto the tip");
  }
  return false;
}

void Peg002Procedure::to_entrance() {
  enter_stage("to the hole's entrance");
  const double along = hole_.y() - tip_.y() - options_.entrance_gap_mm;
  if (along > 0) {
    const std::string& axis = carrier_axes_[1];
    move_axes({{axis, bench_.motion().status(axis).target + along / carrier_direction_[1].y()}},
              "the tip to " + std::to_string(1000 * options_.entrance_gap_mm) + " um before the hole's entrance");
  }
  at_entrance_ = true;
  pass_start_ = {counts_.align_x, counts_.align_z};
  phase_ = Phase::kAlignX;
}

bool Peg002Procedure::align_z_in_side_camera() {
  enter_stage("align Z in the side camera (CCD-2)");
  ++counts_.side_z;
  const Scene scene = believed_scene();
  const SceneModel& rod = scene.model(options_.rod);
  CoaxialOffsetSearch search;
  search.camera = scene.camera(options_.ccd2);
  search.hole_centre = datum_point(rod, "hole_centre");
  search.hole_axis = (rod.world_from_model.linear() * rod.model->datum("hole_axis").other).normalized();
  search.rod_radius_mm = options_.rod_diameter_mm / 2;
  search.peg_tip = tip_;
  search.peg_axis = carrier_direction_[1].normalized();
  search.peg_radius_mm = options_.peg_diameter_mm / 2;
  search.across = Eigen::Vector3d::UnitZ();
  search.side = 1;  // the lit top (the scene's lights come from above)
  search.search_px = options_.side_search_px;
  search.min_step = options_.min_peg_contrast / 3;
  // Several frames of the still bench: their median, and their spread in the sigma (the sensor's
  // noise; the frames of one measurement agreed to about 1.5 um on the benches measured).
  std::vector<double> offsets, sigmas;
  CoaxialOffset o;
  for (int f = 0; f < options_.side_frames; ++f) {
    o = measure_coaxial_offset(grab(options_.ccd2), search);
    if (!o.ok()) throw Error("missing features: " + o.failure);
    offsets.push_back(o.offset_mm);
    sigmas.push_back(o.sigma_mm);
  }
  auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  double spread = 0;
  if (offsets.size() > 1) {
    double mean = 0;
    for (double v : offsets) mean += v / static_cast<double>(offsets.size());
    for (double v : offsets) spread += (v - mean) * (v - mean) / static_cast<double>(offsets.size() - 1);
    spread = std::sqrt(spread);
  }
  const double e = -median(offsets);  // hole minus tip along Z
  side_z_error_mm_ = e;
  side_z_sigma_mm_ = std::hypot(median(sigmas), spread);
  if (simulated_) {
    const Scene truth = simulated_->world().true_scene();
    const double true_e = (datum_point(truth.model(options_.rod), "hole_centre") - datum_point(truth.model(options_.peg), "tip")).z();
    side_z_truth_error_mm_ = e - true_e;
  }
  nlohmann::json frames_um = nlohmann::json::array();
  for (double v : offsets) frames_um.push_back(-1000 * v);
  log_estimate("Z in the side camera (" + options_.ccd2 + ")", {{"dz_um", 1000 * e}},
               {{"frames_dz_um", frames_um}, {"px_per_mm", o.px_per_mm}, {"sigma_um", 1000 * side_z_sigma_mm_},
                {"edge_blur_px", o.edge_sigma_px}, {"rod_diameter_px", o.rod_diameter_px}, {"rod_face_px", {o.rod_face_px.x(), o.rod_face_px.y()}},
                {"peg_end_px", {o.peg_end_px.x(), o.peg_end_px.y()}},
                {"rod_axis_rms_px", o.rod.rms_px}, {"peg_axis_rms_px", o.peg.rms_px}, {"rod_edge_stations", o.rod_edge_points},
                {"peg_edge_stations", o.peg_edge_points}, {"ccd3_dz_um", 1000 * (hole_ - tip_).z()}});
  if (std::abs(e) < options_.align_tolerance_mm) return true;
  if (counts_.side_z > options_.max_align_cycles) {
    throw Error("Z alignment in " + options_.ccd2 + " did not converge below " + std::to_string(1000 * options_.align_tolerance_mm) +
                " um within " + std::to_string(options_.max_align_cycles) + " cycles (last error " + std::to_string(1000 * e) + " um)");
  }
  // The assembly stage takes the rod (and the hole) to the tip, as in align Z.
  move_axes({{object_z_axis_, bench_.motion().status(object_z_axis_).target - e / object_z_direction_.z()}},
            "align Z in the side camera: hole onto the tip");
  return false;
}

void Peg002Procedure::go_no_go() {
  enter_stage("go/no-go");
  // The Z alignment's last cycle measured after the last move: its estimates stand.
  // With the side camera, Z is its last measurement (taken after its last move).
  Eigen::Vector3d e = hole_ - tip_;
  const double marker_var = std::pow(options_.marker_sigma_px * tip_mm_per_px_, 2);
  double z_var = std::max(0.0, hole_covariance_(2, 2)) + marker_var;
  if (side_z_error_mm_) {
    e.z() = *side_z_error_mm_;
    z_var = side_z_sigma_mm_ * side_z_sigma_mm_;
  }
  const double remaining = std::hypot(e.x(), e.z());
  const double sigma = std::sqrt(std::max(0.0, hole_covariance_(0, 0)) + marker_var + z_var);
  predicted_lateral_mm_ = remaining + options_.sigma_factor * sigma;
  const double clearance = 0.5 * (options_.hole_diameter_mm - options_.peg_diameter_mm);
  const bool go = *predicted_lateral_mm_ <= clearance;
  log_estimate("go/no-go", {{"predicted_lateral_um", 1000 * *predicted_lateral_mm_}},
               {{"remaining_um", 1000 * remaining}, {"sigma_um", 1000 * sigma}, {"radial_clearance_um", 1000 * clearance},
                {"go", go}});
  final_truth_ = truth_now();
  if (!go) {
    throw Error("no-go: predicted lateral error " + std::to_string(1000 * *predicted_lateral_mm_) +
                " um exceeds the radial clearance " + std::to_string(1000 * clearance) + " um (" +
                std::to_string(1000 * (options_.hole_diameter_mm - options_.peg_diameter_mm)) + " um on the diameter)");
  }
  phase_ = Phase::kInsert;
}

void Peg002Procedure::insert() {
  enter_stage("insert along Y");
  const double along = hole_.y() - tip_.y() + options_.insertion_depth_mm;
  const std::string& axis = carrier_axes_[1];
  move_axes({{axis, bench_.motion().status(axis).target + along / carrier_direction_[1].y()}},
            "insert the peg " + std::to_string(1000 * options_.insertion_depth_mm) + " um into the hole");
  log_.log(record_kind::kMeasurement, {{"what", "insertion done"}, {"travel_mm", along}}, truth_json());
  phase_ = Phase::kDone;
  succeed();
}

void Peg002Procedure::on_stop() {
  hw::MotionLayer& motion = bench_.motion();
  std::string failures;
  for (const std::string& axis : motion.axis_names()) {
    try {
      motion.stop(axis);
    } catch (const std::exception& e) {
      failures += (failures.empty() ? "" : "; ") + std::string(e.what());
    }
  }
  log_.log(record_kind::kCommand, {{"command", "stop all axes"}, {"why", "safe state: " + reason()}, {"failures", failures}},
           truth_json());
  if (!failures.empty()) throw Error("stopping the axes: " + failures);
}

}  // namespace loupe::assembly
