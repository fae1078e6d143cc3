#include "assembly/align000_trial.h"

#include "core/error.h"
#include "core/units.h"
#include "render/egl_context.h"

namespace loupe::assembly {

JacobianCalibrationOptions Align000TrialOptions::default_jacobians() {
  JacobianCalibrationOptions o;
  o.validate = false;
  o.moves_per_direction = 2;  // the least the run takes: 25 measurements in all
  return o;
}

void Align000TrialOptions::check() const {
  if (!(initial_rotation_sigma_deg >= 0 && initial_rotation_sigma_deg <= 1.0)) {
    throw Error("align000 trial: initial_rotation_sigma_deg must be in [0, 1]");
  }
  if (!(initial_position_sigma_mm >= 0 && initial_position_sigma_mm <= 0.05)) {
    throw Error("align000 trial: initial_position_sigma_mm must be in [0, 0.05]");
  }
  if (max_procedure_steps < 1 || max_calibration_steps < 1) throw Error("align000 trial: step budgets must be >= 1");
  procedure.check();
  jacobians.check();
}

hw::BenchConfig align000_trial_bench(const hw::BenchConfig& base, std::uint64_t seed, const Align000TrialOptions& options) {
  hw::BenchConfig c = base;
  c.seed = seed;
  if (options.bench_seed) {
    c.seed = *options.bench_seed;
    c.truth.part_seed = seed % (std::uint64_t{1} << 53);  // bench files take seeds below 2^53
  }
  // The parts' initial spread is where they are fed, not a tolerance of the bench as made: it
  // stays as asked whatever the bench's deviation_scale (which multiplies every sigma).
  c.truth.part_rotation_deg = options.initial_rotation_sigma_deg / c.truth.deviation_scale;
  c.truth.part_position_mm = options.initial_position_sigma_mm / c.truth.deviation_scale;
  std::uint64_t k = 0;
  for (auto& cam : c.cameras) {
    if (cam.imaging.is_null()) cam.imaging = nlohmann::json::object();
    // Bench files take seeds below 2^53; Monte-Carlo seeds use all 64 bits.
    cam.imaging["seed"] = (seed % (std::uint64_t{1} << 48)) * 16 + (++k);
  }
  return c;
}

nlohmann::json Align000Outcome::to_json() const {
  nlohmann::json j;
  j["seed"] = seed;
  j["success"] = success;
  j["reason"] = reason;
  j["stage"] = stage;
  if (initial_error) j["initial_error"] = assembly::to_json(*initial_error);
  if (final_error) j["final_error"] = assembly::to_json(*final_error);
  if (after_insertion) j["after_insertion"] = assembly::to_json(*after_insertion);
  j["steps"] = {{"coarse", counts.coarse}, {"fine", counts.fine}, {"position", counts.position},
                {"control", counts.control_steps}, {"fine_rotations", counts.fine_rotations},
                {"insertion", counts.insertion},
                {"procedure", procedure_steps}, {"calibration", calibration_steps}};
  j["bench_time_s"] = bench_time_s;
  return j;
}

TrialRecord to_trial_record(const Align000Outcome& o, int index) {
  TrialRecord r;
  r.index = index;
  r.seed = o.seed;
  r.success = o.success;
  r.failure_reason = o.success ? "" : (o.reason.empty() ? "failed" : o.reason);
  r.stage = o.stage;
  if (o.final_error) {
    const AlignmentError& e = *o.final_error;
    r.scalars["orientation_error_deg"] = e.orientation_error_deg();
    r.scalars["position_error_um"] = e.position_error_um();
    r.scalars["lateral_distance_um"] = e.lateral_distance_um();
    r.scalars["dtheta_x_deg"] = rad_to_deg(e.rotation_rad.x());
    r.scalars["dtheta_y_deg"] = rad_to_deg(e.rotation_rad.y());
    r.scalars["dtheta_z_deg"] = rad_to_deg(e.rotation_rad.z());
    r.scalars["dx_um"] = 1000.0 * e.lateral_mm.x();
    r.scalars["dy_um"] = 1000.0 * e.lateral_mm.y();
  }
  if (o.initial_error) {
    r.scalars["initial_orientation_error_deg"] = o.initial_error->orientation_error_deg();
    r.scalars["initial_position_error_um"] = o.initial_error->position_error_um();
  }
  r.scalars["steps"] = o.counts.control_steps;
  r.scalars["coarse_steps"] = o.counts.coarse;
  r.scalars["fine_steps"] = o.counts.fine;
  r.scalars["position_steps"] = o.counts.position;
  r.scalars["insertion_steps"] = o.counts.insertion;
  r.scalars["procedure_steps"] = o.procedure_steps;
  return r;
}

Align000Trial::Align000Trial(const hw::BenchConfig& base, std::uint64_t seed, const Align000TrialOptions& options,
                             GlContext* context, Session* session)
    : config_(align000_trial_bench(base, seed, options)), seed_(seed), options_(options), session_(session) {
  options_.check();
  if (context == nullptr) {
    own_context_ = EglContext::create();
    context = own_context_.get();
  }
  bench_ = std::make_unique<hw::SimulatedBench>(config_, context);
  imager_ = std::make_unique<ExpectedImager>(*context, config_);
}

const JacobianCalibrationResult* Align000Trial::calibration() const {
  if (!calibration_run_ || calibration_run_->state() != ProcedureState::kSucceeded) return nullptr;
  return &calibration_run_->result();
}

bool Align000Trial::calibrate(Align000Outcome& outcome) {
  outcome.seed = seed_;
  if (!outcome.initial_error) outcome.initial_error = alignment_error(bench_->world().true_scene());
  calibration_run_ = std::make_unique<JacobianCalibrationRun>(*bench_, config_, options_.jacobians);
  while (!is_finished(calibration_run_->state()) && calibration_run_->steps() < options_.max_calibration_steps) {
    calibration_run_->step();
  }
  outcome.calibration_steps = calibration_run_->steps();
  if (calibration_run_->state() != ProcedureState::kSucceeded) {
    outcome.success = false;
    outcome.stage = "jacobian calibration";
    outcome.reason = "jacobian calibration: " +
                     (calibration_run_->reason().empty() ? std::string("did not finish") : calibration_run_->reason());
    return false;
  }
  return true;
}

void Align000Trial::align(const Align000Calibration& calibration, Align000Outcome& outcome) {
  outcome.seed = seed_;
  if (!outcome.initial_error) outcome.initial_error = alignment_error(bench_->world().true_scene());
  procedure_ = std::make_unique<Align000Procedure>(*bench_, config_, calibration, session_, options_.procedure);
  procedure_->set_expected_image(expected_image());
  while (!is_finished(procedure_->state()) && procedure_->steps() < options_.max_procedure_steps) procedure_->step();
  if (!is_finished(procedure_->state())) {
    procedure_->abort("did not finish within " + std::to_string(options_.max_procedure_steps) + " steps");
  }
  outcome.success = procedure_->state() == ProcedureState::kSucceeded;
  outcome.reason = procedure_->reason();
  outcome.stage = procedure_->stage();
  outcome.counts = procedure_->counts();
  outcome.procedure_steps = procedure_->steps();
  outcome.final_error = procedure_->final_truth();
  if (!outcome.final_error) outcome.final_error = procedure_->truth_now();
  if (outcome.success) outcome.after_insertion = procedure_->truth_now();
  outcome.bench_time_s = bench_->world().clock().now_s();
}

Align000Outcome Align000Trial::run() {
  Align000Outcome outcome;
  try {
    if (!calibrate(outcome)) return outcome;
    align(Align000Calibration::from_run(calibration_run_->result()), outcome);
  } catch (const std::exception& e) {
    outcome.success = false;
    outcome.reason = std::string("exception: ") + e.what();
  }
  return outcome;
}

}  // namespace loupe::assembly
