#include "assembly/peg002_trial.h"

#include <cmath>
#include <random>

#include "assembly/imaged_board_calibration.h"
#include "core/error.h"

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
  if (max_procedure_steps < 1) throw Error("peg002 trial: max_procedure_steps must be >= 1");
  procedure.check();
}

hw::BenchConfig peg002_trial_bench(const hw::BenchConfig& base, std::uint64_t seed, const Peg002TrialOptions& options) {
  hw::BenchConfig c = base;
  c.seed = seed;
  if (options.bench_seed) {
    c.seed = *options.bench_seed;
    c.truth.part_seed = seed % (std::uint64_t{1} << 53);  // bench files take seeds below 2^53
  }
  std::uint64_t k = 0;
  for (auto& cam : c.cameras) {
    if (cam.imaging.is_null()) cam.imaging = nlohmann::json::object();
    // Bench files hold seeds below 2^53 (JSON numbers): 48 bits of the trial's seed, 4 per camera.
    cam.imaging["seed"] = (seed & ((std::uint64_t{1} << 48) - 1)) * 16 + (++k);
  }
  return c;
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
  j["intrinsics_fx_error_pct"] = opt(intrinsics_fx_error_pct);
  j["intrinsics_principal_point_error_px"] = opt(intrinsics_principal_point_error_px);
  j["intrinsics_flags"] = intrinsics_flags;
  j["side_z_error_um"] = opt(side_z_error_um);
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
  r.stage = o.stage;
  if (o.registration_error_px) r.scalars["registration_error_px"] = *o.registration_error_px;
  if (o.at_insertion) r.scalars["lateral_error_um"] = 1000 * o.at_insertion->lateral_mm();
  if (o.predicted_lateral_um) r.scalars["predicted_lateral_um"] = *o.predicted_lateral_um;
  if (o.e_av_px) r.scalars["e_av_px"] = *o.e_av_px;
  if (o.intrinsics_fx_error_pct) r.scalars["intrinsics_fx_error_pct"] = *o.intrinsics_fx_error_pct;
  if (o.intrinsics_principal_point_error_px) {
    r.scalars["intrinsics_principal_point_error_px"] = *o.intrinsics_principal_point_error_px;
  }
  if (o.side_z_error_um) r.scalars["side_z_error_um"] = *o.side_z_error_um;
  r.scalars["align_x_steps"] = o.counts.align_x;
  r.scalars["align_z_steps"] = o.counts.align_z;
  r.scalars["procedure_steps"] = o.procedure_steps;
  return r;
}

Peg002Trial::Peg002Trial(const hw::BenchConfig& base, std::uint64_t seed, const Peg002TrialOptions& options,
                         GlContext* context, Session* session)
    : config_(peg002_trial_bench(base, seed, options)), seed_(seed), options_(options), session_(session) {
  // CCD-3's pose prior is the mounting tolerance the bench file declares (not what the simulated
  // bench was made with, which deviation_scale may have made worse).
  if (config_.truth.camera_rotation_deg > 0) options_.procedure.camera_rotation_sigma_deg = config_.truth.camera_rotation_deg;
  if (config_.truth.camera_position_mm > 0) options_.procedure.camera_position_sigma_mm = config_.truth.camera_position_mm;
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

const Peg002Calibration& Peg002Trial::calibration() {
  if (calibration_) return *calibration_;
  if (options_.calibration_target_model.empty()) {
    throw Error("peg002 trial: no calibration target model (the chessboard .glb shown to CCD-3 for its intrinsics)");
  }
  const std::string& ccd3 = options_.procedure.ccd3;
  const BoardCalibrationSetup setup = board_calibration_setup(
      config_, bench_->world().nominal_scene().camera(ccd3), options_.calibration_target_model);
  const ImagedBoardCalibration imaged = calibrate_from_imaged_boards(*bench_, ccd3, setup);
  Peg002Calibration c;
  c.board_views = imaged.views;
  c.intrinsics_options = imaged.solve.run.options;
  calibration_ = std::move(c);
  return *calibration_;
}

Peg002Outcome Peg002Trial::run() {
  Peg002Outcome o;
  o.seed = seed_;
  o.um_per_px = options_.um_per_px;
  o.initial = initial_;
  try {
    procedure_ = std::make_unique<Peg002Procedure>(*bench_, config_, calibration(), session_, options_.procedure);
    o.intrinsics_flags = calibration_->intrinsics_options.describe_flags();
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
    if (procedure_->side_z_truth_error_mm()) o.side_z_error_um = 1000 * *procedure_->side_z_truth_error_mm();
    if (procedure_->counts().registrations > 0) o.e_av_px = procedure_->last_e_av_px();
    if (procedure_->virtual_calibration()) o.calibration_residual_px = procedure_->virtual_calibration()->residual_px;
    if (const auto& zhang = procedure_->intrinsics_calibration()) {
      o.intrinsics_rms_px = zhang->rms_px;
      const PinholeIntrinsics k = zhang->intrinsics();
      const PinholeIntrinsics t = bench_->world().true_camera(options_.procedure.ccd3).pinhole();
      o.intrinsics_fx_error_pct = 100.0 * (k.fx / t.fx - 1.0);
      o.intrinsics_principal_point_error_px = std::hypot(k.cx - t.cx, k.cy - t.cy);
    }
  } catch (const std::exception& e) {
    o.success = false;
    o.reason = std::string("exception: ") + e.what();
  }
  o.bench_time_s = bench_->world().clock().now_s();
  return o;
}

}  // namespace loupe::assembly
