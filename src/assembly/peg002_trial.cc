#include "assembly/peg002_trial.h"

#include <cmath>
#include <random>

#include "core/error.h"
#include "core/units.h"

namespace loupe::assembly {

void Peg002TrialOptions::check() const {
  // CCD-3's zoom lens covers 3 to 5 um/px (paper 002 §II.A; the bench's zoom_range 0.8-1.33).
  if (!(um_per_px >= 3.0 - 1e-9 && um_per_px <= 5.0 + 1e-9)) {
    throw Error("peg002 trial: um_per_px must be in [3, 5] (CCD-3's zoom range), got " + std::to_string(um_per_px));
  }
  if (!feed_offset_mm.allFinite() || feed_offset_mm.cwiseAbs().maxCoeff() > 3.0) {
    throw Error("peg002 trial: feed_offset_mm must be finite and within 3 mm per axis");
  }
  if (!(feed_sigma_mm >= 0 && feed_sigma_mm <= 0.5)) throw Error("peg002 trial: feed_sigma_mm must be in [0, 0.5]");
  if (board_views < 3) throw Error("peg002 trial: board_views must be >= 3");
  if (!(board_corner_sigma_px >= 0)) throw Error("peg002 trial: board_corner_sigma_px must be >= 0");
  if (max_procedure_steps < 1) throw Error("peg002 trial: max_procedure_steps must be >= 1");
  procedure.check();
}

hw::BenchConfig peg002_trial_bench(const hw::BenchConfig& base, std::uint64_t seed) {
  hw::BenchConfig c = base;
  c.seed = seed;
  std::uint64_t k = 0;
  for (auto& cam : c.cameras) {
    if (cam.imaging.is_null()) cam.imaging = nlohmann::json::object();
    // Bench files hold seeds below 2^53 (JSON numbers): 48 bits of the trial's seed, 4 per camera.
    cam.imaging["seed"] = (seed & ((std::uint64_t{1} << 48) - 1)) * 16 + (++k);
  }
  return c;
}

std::vector<calib::CalibrationView> peg002_board_views(const Camera& camera, double distance_mm, int views,
                                                       double sigma_px, std::uint64_t seed) {
  if (views < 3) throw Error("peg002 board views: at least 3 views are needed");
  if (!camera.is_pinhole()) throw Error("peg002 board views: camera '" + camera.name + "' is not a pinhole camera");
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma_px);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Eigen::Isometry3d world_from_cam = camera.cam_from_world.inverse();
  std::vector<calib::CalibrationView> out;
  for (int v = 0; v < views; ++v) {
    // Tilted up to 25 deg about the camera's x and y (Zhang needs views that are not parallel),
    // the board's middle somewhere in the view, near the working distance.
    const double ax = deg_to_rad(25.0 * (v % 2 == 0 ? 1 : -1) * (0.4 + 0.6 * std::abs(u(rng))));
    const double ay = deg_to_rad(25.0 * ((v / 2) % 2 == 0 ? 1 : -1) * (0.4 + 0.6 * std::abs(u(rng))));
    const Eigen::Matrix3d r = (Eigen::AngleAxisd(ax, Eigen::Vector3d::UnitX()) *
                               Eigen::AngleAxisd(ay, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(deg_to_rad(10.0 * u(rng)), Eigen::Vector3d::UnitZ()))
                                  .toRotationMatrix();
    const Eigen::Vector3d middle(8.5 + 3.0 * u(rng), 5.0 + 2.0 * u(rng), 0.0);
    const Eigen::Vector3d at(0.5 * u(rng), 0.5 * u(rng), distance_mm * (1.0 + 0.03 * u(rng)));
    calib::CalibrationView view;
    view.name = "board view " + std::to_string(v + 1);
    for (int j = 0; j < 9; ++j) {
      for (int i = 0; i < 16; ++i) {
        const Eigen::Vector3d board(1.0 + i, 1.0 + j, 0.0);
        const Eigen::Vector3d in_cam = r * (board - middle) + at;
        const Eigen::Vector2d px = camera.project(world_from_cam * in_cam);
        if (!px.allFinite() || px.x() < 10 || px.y() < 10 || px.x() > camera.width - 11 || px.y() > camera.height - 11) {
          continue;
        }
        view.object_points.emplace_back(static_cast<float>(board.x()), static_cast<float>(board.y()), 0.0f);
        view.image_points.emplace_back(static_cast<float>(px.x() + noise(rng)), static_cast<float>(px.y() + noise(rng)));
      }
    }
    if (view.object_points.size() >= 12) out.push_back(std::move(view));
  }
  if (static_cast<int>(out.size()) < 3) throw Error("peg002 board views: fewer than 3 views show enough corners");
  return out;
}

nlohmann::json Peg002Outcome::to_json() const {
  auto truth = [](const std::optional<Peg002TruthError>& e) -> nlohmann::json {
    if (!e) return nullptr;
    return {{"tip_in_hole_um", {1000 * e->tip_in_hole_mm.x(), 1000 * e->tip_in_hole_mm.y(), 1000 * e->tip_in_hole_mm.z()}},
            {"lateral_um", 1000 * e->lateral_mm()}};
  };
  auto opt = [](const std::optional<double>& v) -> nlohmann::json { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); };
  nlohmann::json j;
  j["seed"] = seed;
  j["um_per_px"] = um_per_px;
  j["success"] = success;
  j["reason"] = reason;
  j["stage"] = stage;
  j["initial"] = truth(initial);
  j["at_insertion"] = truth(at_insertion);
  j["after"] = truth(after);
  j["registration_error_px"] = opt(registration_error_px);
  j["predicted_lateral_um"] = opt(predicted_lateral_um);
  j["e_av_px"] = opt(e_av_px);
  j["calibration_residual_px"] = opt(calibration_residual_px);
  j["intrinsics_rms_px"] = opt(intrinsics_rms_px);
  j["steps"] = {{"align_x", counts.align_x}, {"align_z", counts.align_z}, {"registrations", counts.registrations},
                {"calibration_pairs", counts.calibration_pairs}, {"procedure", procedure_steps}};
  j["bench_time_s"] = bench_time_s;
  return j;
}

TrialRecord to_trial_record(const Peg002Outcome& o, int index) {
  TrialRecord r;
  r.index = index;
  r.seed = o.seed;
  r.success = o.success;
  r.failure_reason = o.success ? "" : (o.reason.empty() ? "failed" : o.reason);
  if (o.registration_error_px) r.scalars["registration_error_px"] = *o.registration_error_px;
  if (o.at_insertion) r.scalars["lateral_error_um"] = 1000 * o.at_insertion->lateral_mm();
  if (o.predicted_lateral_um) r.scalars["predicted_lateral_um"] = *o.predicted_lateral_um;
  if (o.e_av_px) r.scalars["e_av_px"] = *o.e_av_px;
  r.scalars["align_x_steps"] = o.counts.align_x;
  r.scalars["align_z_steps"] = o.counts.align_z;
  r.scalars["procedure_steps"] = o.procedure_steps;
  return r;
}

Peg002Trial::Peg002Trial(const hw::BenchConfig& base, std::uint64_t seed, const Peg002TrialOptions& options,
                         GlContext* context, Session* session)
    : config_(peg002_trial_bench(base, seed)), seed_(seed), options_(options), session_(session) {
  options_.check();
  bench_ = std::make_unique<hw::SimulatedBench>(config_, context);
  bench_->set_zoom(options_.procedure.ccd3, options_.zoom());
  initial_ = peg002_truth_error(bench_->world().true_scene(), options_.procedure.rod, options_.procedure.peg);
  // The feeding position, through the motion layer like everything else.
  std::mt19937_64 rng(seed ^ 0x9e3779b97f4a7c15ull);
  std::normal_distribution<double> n(0.0, options_.feed_sigma_mm);
  hw::MotionLayer& motion = bench_->motion();
  for (const auto& s : config_.stages) {
    if (s.role != hw::StageRole::kCarrier) continue;
    for (const auto& ax : s.axes) {
      int k = 0;
      ax.direction.cwiseAbs().maxCoeff(&k);
      const double offset = (options_.feed_offset_mm(k) + n(rng)) * (ax.direction(k) >= 0 ? 1.0 : -1.0);
      motion.move_to(ax.drive.name, motion.status(ax.drive.name).target + offset);
    }
  }
  bench_->settle(30.0);
}

Peg002Calibration Peg002Trial::calibration() const {
  const Camera truth = bench_->world().true_camera(options_.procedure.ccd3);
  // The working distance: the true camera's depth of the true hole centre.
  const Scene scene = bench_->world().true_scene();
  const SceneModel& rod = scene.model(options_.procedure.rod);
  const double distance = (truth.cam_from_world * (rod.world_from_model * rod.model->datum("hole_centre").point)).z();
  Peg002Calibration c;
  c.board_views = peg002_board_views(truth, distance, options_.board_views, options_.board_corner_sigma_px, seed_ * 7 + 3);
  return c;
}

Peg002Outcome Peg002Trial::run() {
  Peg002Outcome o;
  o.seed = seed_;
  o.um_per_px = options_.um_per_px;
  o.initial = initial_;
  try {
    procedure_ = std::make_unique<Peg002Procedure>(*bench_, config_, calibration(), session_, options_.procedure);
    while (!is_finished(procedure_->state()) && procedure_->steps() < options_.max_procedure_steps) procedure_->step();
    if (!is_finished(procedure_->state())) {
      procedure_->abort("did not finish within " + std::to_string(options_.max_procedure_steps) + " steps");
    }
    o.success = procedure_->state() == ProcedureState::kSucceeded;
    o.reason = procedure_->reason();
    o.stage = procedure_->stage();
    o.counts = procedure_->counts();
    o.procedure_steps = procedure_->steps();
    o.at_insertion = procedure_->final_truth();
    o.after = procedure_->truth_now();
    o.registration_error_px = procedure_->registration_error_px();
    if (procedure_->predicted_lateral_mm()) o.predicted_lateral_um = 1000 * *procedure_->predicted_lateral_mm();
    if (procedure_->counts().registrations > 0) o.e_av_px = procedure_->last_e_av_px();
    if (procedure_->virtual_calibration()) o.calibration_residual_px = procedure_->virtual_calibration()->residual_px;
    if (procedure_->intrinsics_calibration()) o.intrinsics_rms_px = procedure_->intrinsics_calibration()->rms_px;
  } catch (const std::exception& e) {
    o.success = false;
    o.reason = std::string("exception: ") + e.what();
  }
  o.bench_time_s = bench_->world().clock().now_s();
  return o;
}

}  // namespace loupe::assembly
