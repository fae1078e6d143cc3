#include "hw/simulated_world.h"

#include <algorithm>
#include <random>

#include "core/error.h"
#include "core/units.h"

namespace loupe::hw {
namespace {

// A random rotation of about `sigma_rad` (each axis-angle component N(0, sigma)).
// Unit draws scaled (the same values as a distribution of that sigma would give), so that a
// declared sigma of 0 is a valid draw.
Eigen::Matrix3d small_rotation(std::mt19937_64& rng, double sigma_rad) {
  std::normal_distribution<double> n(0.0, 1.0);
  // z first: the order g++ evaluated the arguments of the Vector3d(n(rng), n(rng), n(rng)) this
  // once was, so that every seed's bench comes out as it always has.
  const double z = n(rng), y = n(rng), x = n(rng);
  const Eigen::Vector3d w = sigma_rad * Eigen::Vector3d(x, y, z);
  if (w.norm() == 0) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(w.norm(), w.normalized()).matrix();
}

Eigen::Vector3d small_offset(std::mt19937_64& rng, double sigma) {
  std::normal_distribution<double> n(0.0, 1.0);
  const double x = n(rng), y = n(rng), z = n(rng);  // in this order
  return sigma * Eigen::Vector3d(x, y, z);
}

std::shared_ptr<const Model> scaled_copy(const Model& model, double scale) {
  Model m = model;
  for (auto& part : m.parts) {
    for (auto& p : part.positions) p *= static_cast<float>(scale);
  }
  for (auto& d : m.datums) {
    d.point *= scale;
    if (d.kind == Datum::Kind::kSegment) d.other *= scale;
  }
  return std::make_shared<const Model>(std::move(m));
}

Eigen::Matrix4d to_matrix(const Eigen::Isometry3d& t) { return t.matrix(); }

nlohmann::json matrix_json(const Eigen::MatrixXd& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < m.rows(); ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (int c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(row);
  }
  return rows;
}

}  // namespace

SimulatedWorld::SimulatedWorld(const BenchConfig& config) : config_(config) {
  std::mt19937_64 rng(config_.seed);
  const TruthDeviations d = config_.truth.as_made();
  std::normal_distribution<double> unit(0.0, 1.0);

  // Parts as made: scaled about their own origin, placed slightly off. With a part seed they draw
  // from it; the bench's generator then makes the same draws as without one (and discards them),
  // so the cameras and stages below come out exactly as the bench's seed alone makes them.
  truth_initial_ = config_.nominal;
  std::mt19937_64 part_rng(d.part_seed.value_or(0));
  std::normal_distribution<double> part_unit(0.0, 1.0);
  for (auto& sm : truth_initial_.models) {
    std::mt19937_64& r = d.part_seed ? part_rng : rng;
    const double scale = 1.0 + d.part_scale_rel * (d.part_seed ? part_unit(r) : unit(r));
    part_scales_.push_back(scale);
    sm.model = scaled_copy(*sm.model, scale);
    const Eigen::Isometry3d error = Eigen::Translation3d(small_offset(r, d.part_position_mm)) *
                                    Eigen::Isometry3d(small_rotation(r, deg_to_rad(d.part_rotation_deg)));
    sm.world_from_model = sm.world_from_model * error;
    if (d.part_seed) {  // the same draws from the bench's generator, discarded
      (void)unit(rng);
      (void)small_offset(rng, d.part_position_mm);
      (void)small_rotation(rng, deg_to_rad(d.part_rotation_deg));
    }
  }
  // Cameras as mounted and as their optics really are.
  for (auto& cam : truth_initial_.cameras) {
    const Eigen::Isometry3d error = Eigen::Translation3d(small_offset(rng, d.camera_position_mm)) *
                                    Eigen::Isometry3d(small_rotation(rng, deg_to_rad(d.camera_rotation_deg)));
    cam.cam_from_world = error * cam.cam_from_world;
    const double fx_scale = 1.0 + d.focal_length_rel * unit(rng);
    const double fy_scale = fx_scale * (1.0 + 0.1 * d.focal_length_rel * unit(rng));
    const double du = d.principal_point_px * unit(rng), dv = d.principal_point_px * unit(rng);
    if (cam.is_pinhole()) {
      auto in = cam.pinhole();
      in.fx *= fx_scale;
      in.fy *= fy_scale;
      in.cx += du;
      in.cy += dv;
      cam.intrinsics = in;
    } else {
      auto in = cam.telecentric();
      in.sx *= fx_scale;
      in.sy *= fy_scale;
      in.cx += du;
      in.cy += dv;
      cam.intrinsics = in;
    }
  }
  // Stages: drives with scale errors, axes slightly misaligned.
  std::vector<std::vector<std::shared_ptr<StepperAxis>>> drives;
  for (const StageConfig& sc : config_.stages) {
    TrueStage stage{&sc, {}};
    drives.emplace_back();
    for (const AxisConfig& ac : sc.axes) {
      StepperAxisOptions drive = ac.drive;
      drive.scale_error = d.axis_scale_rel * unit(rng);
      auto axis = std::make_shared<StepperAxis>(drive);
      const Eigen::Vector3d direction =
          (small_rotation(rng, deg_to_rad(d.axis_misalignment_deg)) * ac.direction).normalized();
      stage.axes.push_back({axis, direction, ac.pivot_mm});
      drives.back().push_back(axis);
    }
    stages_.push_back(std::move(stage));
  }
  // The motion layer commands the drives directly, or over the serial driver.
  if (config_.serial_stages) serial_ = std::make_unique<SerialStages>(drives, drives_mutex_);
  for (std::size_t s = 0; s < stages_.size(); ++s) {
    for (std::size_t a = 0; a < drives[s].size(); ++a) {
      const std::shared_ptr<Axis> axis = serial_ ? serial_->axis(drives[s][a]->name()) : drives[s][a];
      motion_.add_axis(axis, config_.stages[s].axes[a].limits);
    }
  }
}

void SimulatedWorld::advance(double dt_s) {
  if (!(dt_s >= 0)) throw Error("simulated world: negative time step");
  // 1 ms steps: at the stages' 1 mm/s a contact is caught within 1 um of travel.
  constexpr double kStep = 0.001;
  while (dt_s > 0) {
    const double h = std::min(dt_s, kStep);
    dt_s -= h;
    // Held for the step: an emergency stop from another thread lands between steps.
    const auto lock = motion_.hold();
    std::optional<std::string> contact;
    {
      std::lock_guard drives_lock(drives_mutex_);
      clock_.advance(h);
      bool moving = false;
      for (auto& stage : stages_) {
        for (auto& axis : stage.axes) {
          moving = moving || axis.drive->status().moving;
          axis.drive->advance(h);
        }
      }
      if (moving && !config_.contacts.empty() && !contact_) contact = find_contact(config_.contacts, true_scene());
    }
    // Outside the drives' lock: over serial stages, stopping them needs their controllers' threads.
    if (contact) {
      contact_ = contact;
      motion_.report_fault("contact: " + *contact);
    }
  }
  motion_.poll();
}

double SimulatedWorld::settle(double max_s, double step_s) {
  double t = 0;
  while (motion_.any_moving() && t < max_s) {
    advance(step_s);
    t += step_s;
  }
  return t;
}

Eigen::Isometry3d SimulatedWorld::stage_motion(const std::string& name, bool is_camera) const {
  const auto lock = motion_.hold();  // the drives' true positions, consistent with each other
  std::lock_guard drives_lock(drives_mutex_);
  Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
  for (const TrueStage& stage : stages_) {
    const auto& list = is_camera ? stage.config->carries_cameras : stage.config->carries_models;
    if (std::find(list.begin(), list.end(), name) == list.end()) continue;
    for (const TrueAxis& axis : stage.axes) {
      const double travel = axis.drive->true_position() - axis.drive->options().initial_position;
      Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
      if (axis.drive->kind() == AxisKind::kTranslation) {
        t.translation() = travel * axis.direction;
      } else {
        t = Eigen::Translation3d(axis.pivot_mm) * Eigen::AngleAxisd(travel, axis.direction) *
            Eigen::Translation3d(-axis.pivot_mm);
      }
      motion = motion * t;
    }
  }
  return motion;
}

namespace {

void apply_zoom(Camera& cam, double zoom) {
  if (zoom == 1.0) return;
  if (cam.is_pinhole()) {
    auto in = cam.pinhole();
    in.fx *= zoom;
    in.fy *= zoom;
    in.s *= zoom;
    cam.intrinsics = in;
  } else {
    auto in = cam.telecentric();
    in.sx *= zoom;
    in.sy *= zoom;
    cam.intrinsics = in;
  }
}

}  // namespace

void SimulatedWorld::set_zoom(const std::string& camera, double zoom) {
  if (!config_.nominal.has_camera(camera)) config_.nominal.camera(camera);  // throws, listing them
  double lo = 1.0, hi = 1.0;
  for (const auto& c : config_.cameras) {
    if (c.camera == camera) {
      lo = c.zoom_min;
      hi = c.zoom_max;
    }
  }
  if (!(zoom >= lo && zoom <= hi)) {
    throw Error("camera '" + camera + "': zoom " + std::to_string(zoom) + " outside its range [" +
                std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
  zoom_[camera] = zoom;
}

double SimulatedWorld::zoom(const std::string& camera) const {
  auto it = zoom_.find(camera);
  return it == zoom_.end() ? 1.0 : it->second;
}

Scene SimulatedWorld::nominal_scene() const {
  Scene scene = config_.nominal;
  for (auto& cam : scene.cameras) apply_zoom(cam, zoom(cam.name));
  return scene;
}

Scene SimulatedWorld::true_scene() const {
  Scene scene = truth_initial_;
  for (auto& cam : scene.cameras) apply_zoom(cam, zoom(cam.name));
  for (auto& sm : scene.models) sm.world_from_model = stage_motion(sm.name, false) * sm.world_from_model;
  for (auto& cam : scene.cameras) {
    const Eigen::Isometry3d world_from_cam = stage_motion(cam.name, true) * cam.cam_from_world.inverse();
    cam.cam_from_world = world_from_cam.inverse();
  }
  const auto lock = motion_.hold();
  if (target_) {
    // The operator clears the field for the target: the parts are out of the cameras' sight (not
    // rendered) while their contacts still apply.
    for (auto& sm : scene.models) sm.visible = false;
    scene.models.push_back(*target_);
  }
  return scene;
}

void SimulatedWorld::hold_target(const std::string& name, std::shared_ptr<const Model> target,
                                 const Eigen::Isometry3d& world_from_target) {
  if (!target) throw Error("calibration target '" + name + "': no model given");
  for (const auto& sm : truth_initial_.models) {
    if (sm.name == name) throw Error("calibration target '" + name + "': the bench has a part of that name");
  }
  const auto lock = motion_.hold();
  SceneModel sm;
  sm.name = name;
  sm.model = std::move(target);
  sm.world_from_model = world_from_target;
  target_ = std::move(sm);
}

void SimulatedWorld::release_target() {
  const auto lock = motion_.hold();
  target_.reset();
}

std::optional<Eigen::Isometry3d> SimulatedWorld::world_from_target() const {
  const auto lock = motion_.hold();
  if (!target_) return std::nullopt;
  return target_->world_from_model;
}

Camera SimulatedWorld::true_camera(const std::string& name) const {
  return true_scene().camera(name);
}

nlohmann::json SimulatedWorld::truth_json() const {
  const Scene scene = true_scene();
  nlohmann::json j;
  j["time_s"] = clock_.now_s();
  j["seed"] = config_.seed;
  if (config_.truth.part_seed) j["part_seed"] = *config_.truth.part_seed;
  if (config_.truth.deviation_scale != 1.0) j["deviation_scale"] = config_.truth.deviation_scale;
  for (std::size_t i = 0; i < part_scales_.size(); ++i) {
    const auto& sm = scene.models[i];
    j["models"][sm.name] = {{"world_from_model", matrix_json(to_matrix(sm.world_from_model))},
                            {"scale", part_scales_[i]}};
  }
  if (scene.models.size() > part_scales_.size()) {
    const auto& target = scene.models.back();
    j["calibration_target"] = {{"name", target.name},
                               {"world_from_target", matrix_json(to_matrix(target.world_from_model))}};
  }
  for (const auto& cam : scene.cameras) {
    nlohmann::json c;
    c["cam_from_world"] = matrix_json(to_matrix(cam.cam_from_world));
    c["width"] = cam.width;
    c["zoom"] = zoom(cam.name);
    c["height"] = cam.height;
    if (cam.is_pinhole()) {
      c["model"] = "pinhole";
      c["K"] = matrix_json(cam.pinhole().K());
      c["distortion"] = cam.pinhole().distortion;
    } else {
      c["model"] = "telecentric";
      c["px_per_mm"] = {cam.telecentric().sx, cam.telecentric().sy};
      c["principal_point"] = {cam.telecentric().cx, cam.telecentric().cy};
    }
    j["cameras"][cam.name] = c;
  }
  std::lock_guard drives_lock(drives_mutex_);
  for (const TrueStage& stage : stages_) {
    for (const TrueAxis& axis : stage.axes) {
      const bool rot = axis.drive->kind() == AxisKind::kRotation;
      const AxisStatus s = axis.drive->status();
      j["axes"][axis.drive->name()] = {
          {"stage", stage.config->name},
          {rot ? "true_position_deg" : "true_position_mm",
           rot ? rad_to_deg(axis.drive->true_position()) : axis.drive->true_position()},
          {rot ? "encoder_deg" : "encoder_mm", rot ? rad_to_deg(s.position) : s.position},
          {"direction", {axis.direction.x(), axis.direction.y(), axis.direction.z()}},
          {"scale_error", axis.drive->options().scale_error}};
    }
  }
  return j;
}

}  // namespace loupe::hw
